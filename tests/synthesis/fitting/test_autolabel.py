"""Landmarks without hand labels (issue 20, item 1): dlib's 68 points on frames chosen to cover a
recording, the AAM built from them tracking the rest, judged against the default actor's own
landmarks on the points both schemes share; and the commands without --labels."""

from __future__ import annotations

import numpy as np
import pytest

from synthesis.corpus import Corpus
from synthesis.fitting.autolabel import SHARED_68_106, automatic_labels, shared_point_errors
from synthesis.fitting.evaluation import interocular
from synthesis.fitting.trackfile import load_track
from synthesis.pointsets import scheme_for
from tests.synthesis.fitting.test_cli import run

pytest.importorskip("dlib", reason="the landmarks extra: pip install '.[landmarks]'")


def shared_errors(tracked: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Per frame: mean distance over the shared points, as a fraction of the true inter-ocular distance."""
    return np.array([shared_point_errors(t68, t106).mean() for t68, t106 in zip(tracked, truth, strict=True)])


def test_shared_points_belong_to_the_same_contours():
    ibug, ours = scheme_for(68).groups, scheme_for(106).groups

    def group(groups, index):
        return next(name for name, members in groups.items() if index in members)

    assert len(SHARED_68_106) == 48 and len({a for a, _ in SHARED_68_106}) == 48
    for a, b in SHARED_68_106:
        assert group(ibug, a) == group(ours, b), (a, b)
    # corners and middles: the first, the middle and the last of each ring as both number them
    for name in ("eye_left", "lips_outer", "lips_inner"):
        pairs = [(a, b) for a, b in SHARED_68_106 if a in ibug[name]]
        assert pairs[0] == (ibug[name][0], ours[name][0])
        assert (ibug[name][len(ibug[name]) // 2], ours[name][len(ours[name]) // 2]) in pairs


def test_shared_point_errors_against_a_known_shift():
    import json

    from synthesis.pointsets import IDENTITY_FIXTURE

    truth = np.array(json.loads(IDENTITY_FIXTURE.read_text())["points"], float)
    found = np.zeros((68, 2))
    for a, b in SHARED_68_106:
        found[a] = truth[b] + [3.0, 4.0]  # 5 pixels off, every shared point
    iod = interocular(truth, scheme_for(106).groups)
    assert shared_point_errors(found, truth) == pytest.approx(np.full(48, 5.0 / iod))


@pytest.mark.slow
def test_labels_found_by_dlib_cover_the_clip_and_sit_on_the_face(small_corpus):
    corpus = Corpus.open(small_corpus[0])
    clip = corpus.clips("speech", "test")[0]
    labels = automatic_labels(corpus.root / clip["video"], n_frames=8)
    assert len(labels) == 8 and all(points.shape == (68, 2) for points in labels.values())
    frames = sorted(labels)
    assert frames[-1] - frames[0] >= clip["frames"] // 3  # spread over the clip, not one stretch
    truth = corpus.landmarks(clip)
    errors = shared_errors(np.stack([labels[i] for i in frames]), truth[frames])
    assert np.median(errors) < 0.05, errors


@pytest.mark.slow
def test_track_without_labels_finds_them_and_tracks_every_frame(small_corpus, tmp_path):
    corpus = Corpus.open(small_corpus[0])
    clip = corpus.clips("speech", "test")[0]
    out = tmp_path / "track.npz"
    result = run("track", corpus.root / clip["video"], "-o", out)
    assert result.returncode == 0, result.stderr
    track, meta = load_track(out)
    assert meta["scheme"] == "ibug68" and track.landmarks.shape == (clip["frames"], 68, 2)
    assert 2 <= len(meta["labelled_frames"]) <= 24
    errors = shared_errors(track.landmarks, corpus.landmarks(clip))
    assert np.median(errors) < 0.05 and not track.lost.any()


def test_a_video_without_a_face_is_refused_naming_it(tmp_path):
    from synthesis.media import VideoWriter

    video = tmp_path / "empty room.mp4"
    with VideoWriter(video, (96, 96), 25, None) as out:
        for _ in range(10):
            out.write(np.full((96, 96, 3), 128, np.uint8))
    result = run("track", video, "-o", tmp_path / "t.npz")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    last = result.stderr.strip().splitlines()[-1]
    assert "no face found in" in last and "empty room.mp4" in last and "--labels" in last
    assert not (tmp_path / "t.npz").exists()
