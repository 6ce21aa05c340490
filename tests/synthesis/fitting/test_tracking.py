"""Tracking through video: accuracy on held-out clips, failure detection and re-initialisation."""

from __future__ import annotations

import numpy as np
import pytest

from synthesis.fitting.evaluation import interocular, normalised_error, perturbed_start
from synthesis.fitting.tracking import FaceTracker


@pytest.fixture(scope="module")
def tracker(small_model, small_fitter):
    corpus, data, _ = small_model
    return FaceTracker(small_fitter, corpus.index["n_points"]).fit(
        list(data.frames.images), list(data.frames.landmarks)
    )


def _errors(corpus, model, track, landmarks):
    return np.array(
        [
            normalised_error(fitted[model.point_index_], truth[model.point_index_], interocular(truth, corpus.groups))
            for fitted, truth in zip(track.landmarks, landmarks, strict=True)
        ]
    )


@pytest.mark.slow
def test_held_out_sentences_are_tracked_without_reinitialisation(small_model, tracker, rng):
    """Issue 6: <= 2% IOD on >= 98% of frames, from a start perturbed by 10%, no re-initialisation."""
    corpus, _, model = small_model
    all_errors = []
    for clip in corpus.clips("speech", "test"):
        frames, landmarks = corpus.frames(clip), corpus.landmarks(clip)
        start = perturbed_start(model.mean_shape_, landmarks[0][model.point_index_], rng, 0.1)
        track = tracker.track(frames, corpus.fps, start=start)
        assert not track.reinitialised.any(), clip["id"]
        assert not track.lost.any()
        all_errors.append(_errors(corpus, model, track, landmarks))
        # Extra points (hair, ears, neck) follow by eq. (10) from the face's parameters.
        extra = np.setdiff1d(np.arange(corpus.index["n_points"]), model.point_index_)
        assert np.linalg.norm(track.landmarks[:, extra] - landmarks[:, extra], axis=2).mean() < 2.5
    errors = np.concatenate(all_errors)
    assert len(errors) > 200
    assert np.mean(errors <= 0.02) >= 0.98


def test_a_jump_is_detected_and_the_face_found_again(small_model, tracker):
    # The face leaps 30 px mid-clip (a cut): warm starting cannot follow, detection must.
    corpus, _, model = small_model
    clip = corpus.clips("speech", "test")[0]
    frames, landmarks = corpus.frames(clip).copy(), corpus.landmarks(clip).copy()
    cut = len(frames) // 2
    shift = 30
    frames[cut:] = np.roll(frames[cut:], shift, axis=2)
    landmarks[cut:, :, 0] += shift
    track = tracker.track(frames, corpus.fps, labels={0: landmarks[0]})
    assert track.reinitialised[cut]
    assert track.reinitialised.sum() <= 2
    errors = _errors(corpus, model, track, landmarks)
    assert np.mean(errors[cut + 1 :] <= 0.02) >= 0.95


def test_frames_without_a_face_are_marked_lost_and_tracking_resumes(small_model, tracker):
    corpus, _, model = small_model
    clip = corpus.clips("speech", "test")[1]
    frames, landmarks = corpus.frames(clip).copy(), corpus.landmarks(clip)
    blank = slice(10, 14)
    frames[blank] = 128
    track = tracker.track(frames, corpus.fps, labels={0: landmarks[0]})
    assert track.lost[blank].all()
    assert not track.lost[20:].any()
    errors = _errors(corpus, model, track, landmarks)
    assert np.mean(errors[20:] <= 0.02) >= 0.95


def test_labelled_frames_keep_their_labels(small_model, tracker):
    corpus, _, _ = small_model
    clip = corpus.clips("speech", "test")[0]
    frames, landmarks = corpus.frames(clip), corpus.landmarks(clip)
    labels = {0: landmarks[0] + 0.25, 7: landmarks[7] - 0.25}
    track = tracker.track(frames, corpus.fps, labels=labels)
    np.testing.assert_allclose(track.landmarks[7], labels[7])
    assert track.params.shape == (len(frames), 17)
    assert track.fit_error.shape == (len(frames),)
