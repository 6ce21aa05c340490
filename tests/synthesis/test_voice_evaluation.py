"""The trajectory measure of issue 5: the per-phone mean-trajectory baseline and the report."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synthesis import voice_evaluation as evaluation
from synthesis.corpus import Corpus
from synthesis.frontend.phones import normalise_phone
from synthesis.hmm.training import clip_phones
from synthesis.voice import load_voice


def test_resampling_keeps_ends_and_linear_ramps(rng):
    ramp = np.linspace(0, 1, 7)[:, None] * rng.normal(size=(1, 4)) + rng.normal(size=(1, 4))
    assert_allclose(evaluation._resample(ramp, 7), ramp, atol=1e-12)
    stretched = evaluation._resample(ramp, 23)
    assert_allclose(stretched[[0, -1]], ramp[[0, -1]], atol=1e-12)
    assert_allclose(np.diff(stretched, 2, axis=0), 0, atol=1e-12)  # still a straight line


@pytest.fixture(scope="module")
def voice_and_corpus(small_voice, small_corpus):
    return load_voice(small_voice), Corpus.open(small_corpus[0])


def _independent_baseline_params(voice, corpus, clip, points=evaluation.BASELINE_POINTS):
    """The baseline written out again with explicit loops: per (emotion, phone) the mean of the
    training segments' parameters sampled at ``points`` evenly spaced times, interpolated back."""
    segments: dict = {}
    for train in corpus.clips("speech", "train"):
        params = np.array(
            [voice.aam.encode(img, pts) for img, pts in zip(corpus.frames(train), corpus.landmarks(train), strict=True)]
        )
        for phone in clip_phones(corpus, train):
            a = min(int(phone.start * corpus.fps), len(params) - 1)
            b = min(max(int(np.ceil(phone.end * corpus.fps)), 1), len(params))
            if b <= a:
                continue
            grid = np.linspace(0, 1, b - a)
            sampled = np.array([[np.interp(t, grid, params[a:b, d]) for d in range(params.shape[1])]
                                for t in np.linspace(0, 1, points)])  # fmt: skip
            for key in (
                (train["emotion"], normalise_phone(phone.name)),
                (None, normalise_phone(phone.name)),
                (None, None),
            ):
                segments.setdefault(key, []).append(sampled)
    out = np.zeros((clip["frames"], voice.aam.n_modes))
    for phone in clip_phones(corpus, clip):
        a = min(int(phone.start * corpus.fps), clip["frames"] - 1)
        b = min(max(int(np.ceil(phone.end * corpus.fps)), 1), clip["frames"])
        if b <= a:
            continue
        for key in ((clip["emotion"], normalise_phone(phone.name)), (None, normalise_phone(phone.name)), (None, None)):
            if key in segments:
                mean = np.mean(segments[key], axis=0)
                break
        for j, t in enumerate(np.linspace(0, 1, b - a)):
            out[a + j] = [np.interp(t, np.linspace(0, 1, points), mean[:, d]) for d in range(mean.shape[1])]
    return out


@pytest.mark.slow
def test_the_baseline_agrees_with_an_independent_computation(voice_and_corpus):
    voice, corpus = voice_and_corpus
    baseline = evaluation.PhoneMeanBaseline(voice, corpus)
    clip = corpus.clips("speech", "test")[0]
    assert_allclose(baseline.predict(corpus, clip), _independent_baseline_params(voice, corpus, clip), atol=1e-9)


@pytest.mark.slow
def test_the_report_compares_decoded_lips_with_the_recorded_landmarks(voice_and_corpus):
    voice, corpus = voice_and_corpus
    report = evaluation.trajectory_report(voice, corpus)
    lips = evaluation.lip_points(voice)
    baseline = evaluation.PhoneMeanBaseline(voice, corpus)
    model_sq, base_sq = [], []
    for clip in corpus.clips("speech", "test"):
        landmarks = corpus.landmarks(clip)[:, voice.aam.point_index_]
        recorded = np.stack([voice.aam.to_model_frame(p) for p in landmarks])[:, lips]
        generated = evaluation.generate_for_clip(voice, corpus, clip)[:, lips]
        played = np.stack([voice.aam.decode(p)[0] for p in baseline.predict(corpus, clip)])[:, lips]
        model_sq.append(np.sum((generated - recorded) ** 2, axis=-1).ravel())
        base_sq.append(np.sum((played - recorded) ** 2, axis=-1).ravel())
    assert report.rmse_model == pytest.approx(np.sqrt(np.concatenate(model_sq).mean()), rel=1e-9)
    assert report.rmse_baseline == pytest.approx(np.sqrt(np.concatenate(base_sq).mean()), rel=1e-9)
    assert report.frames == sum(c["frames"] for c in corpus.clips("speech", "test"))
    # Factoring pose out changes both sides (the recording is then seen through the AAM).
    pose_free = evaluation.trajectory_report(voice, corpus, pose_free=True)
    assert pose_free.rmse_model != pytest.approx(report.rmse_model, rel=1e-3)
