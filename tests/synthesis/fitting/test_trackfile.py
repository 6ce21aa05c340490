"""TRACK.npz: round trip, and refusal of files that are not tracks."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from synthesis.errors import ModelFileError, UsageError
from synthesis.fitting import Track, load_track, save_track


def _track(rng) -> Track:
    n = 5
    return Track(
        rng.random((n, 68, 2)).astype(np.float32),
        rng.random((n, 17)).astype(np.float32),
        rng.random(n).astype(np.float32),
        np.array([True, False, False, False, False]),
        np.zeros(n, bool),
        30.0,
    )


def test_round_trip(tmp_path, rng):
    track = _track(rng)
    save_track(tmp_path / "t.npz", track, video="v.mp4", scheme="ibug68", labelled=[0, 4])
    back, meta = load_track(tmp_path / "t.npz")
    assert meta["format"] == "vtts-track" and meta["labelled_frames"] == [0, 4] and meta["scheme"] == "ibug68"
    assert_array_equal(back.landmarks, track.landmarks)
    assert_array_equal(back.reinitialised, track.reinitialised)
    assert back.fps == 30.0


def test_refusals(tmp_path, rng):
    with pytest.raises(UsageError, match="does not exist: make one with track"):
        load_track(tmp_path / "missing.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ModelFileError, match="not a readable track file"):
        load_track(tmp_path / "junk.npz")
    np.savez(tmp_path / "plain.npz", landmarks=np.zeros(3))
    with pytest.raises(ModelFileError, match="not a track"):
        load_track(tmp_path / "plain.npz")
    from synthesis.files import write_npz_with_meta

    write_npz_with_meta(tmp_path / "old.npz", _track(rng).arrays(), {"format": "vtts-track", "version": 99})
    with pytest.raises(ModelFileError, match="format version 99"):
        load_track(tmp_path / "old.npz")
    write_npz_with_meta(tmp_path / "part.npz", {"fps": np.array(25.0)}, {"format": "vtts-track", "version": 1})
    with pytest.raises(ModelFileError, match="lacks landmarks"):
        load_track(tmp_path / "part.npz")
