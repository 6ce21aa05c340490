"""iBUG .pts files and the two labelling schemes."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synthesis.errors import UsageError
from synthesis.pointsets import read_labelled_frames, read_pts, scheme_for, write_pts


def test_pts_round_trip_with_one_based_file_coordinates(tmp_path):
    points = np.array([[0.0, 0.0], [10.5, 3.25]])
    write_pts(tmp_path / "a.pts", points)
    text = (tmp_path / "a.pts").read_text()
    assert "n_points: 2" in text
    assert "1.000 1.000" in text  # the pixel at the origin is (1, 1) in a .pts file
    assert_allclose(read_pts(tmp_path / "a.pts"), points)


def test_pts_written_by_hand_is_read(tmp_path):
    (tmp_path / "b.pts").write_text("version: 1\nn_points:  3\n{\n1 2\n3 4\n5.5 6.5\n}\n")
    assert_allclose(read_pts(tmp_path / "b.pts"), [[0, 1], [2, 3], [4.5, 5.5]])


@pytest.mark.parametrize(
    "content, fragment",
    [
        ("version: 1\nn_points: 2\n1 2\n3 4\n", "no { ... } block"),
        ("version: 1\nn_points: 3\n{\n1 2\n3 4\n}\n", "declares n_points: 3 but lists 2"),
        ("version: 1\n{\n1 2\nx 4\n}\n", "line 4: 'x 4' is not 'x y'"),
        ("version: 1\n{\n1 nan\n}\n", "not a finite point"),
        ("{\n}\n", "has no points"),
    ],
)
def test_malformed_pts_files_are_refused_by_name(tmp_path, content, fragment):
    path = tmp_path / "bad.pts"
    path.write_text(content)
    with pytest.raises(UsageError, match=r"bad\.pts") as caught:
        read_pts(path)
    assert fragment in str(caught.value)


def test_schemes_by_point_count():
    ibug = scheme_for(68)
    assert ibug.name == "ibug68"
    assert ibug.groups["eye_left"] == list(range(36, 42))
    assert ibug.groups["lips_inner"] == list(range(60, 68))
    ours = scheme_for(106)
    assert ours.name == "vtts106" and "hair" in ours.extension_groups
    with pytest.raises(UsageError, match=r"have 70 points per frame: use the 68-point iBUG scheme"):
        scheme_for(70)


def test_labelled_frame_directory_rules(tmp_path):
    write_pts(tmp_path / "0.pts", np.zeros((68, 2)) + 5)
    write_pts(tmp_path / "000120.pts", np.zeros((68, 2)) + 6)
    labels = read_labelled_frames(tmp_path)
    assert list(labels) == [0, 120]
    write_pts(tmp_path / "7.pts", np.zeros((106, 2)))
    with pytest.raises(UsageError, match=r"0\.pts has 68 points but 7\.pts has 106"):
        read_labelled_frames(tmp_path)
    (tmp_path / "7.pts").unlink()
    write_pts(tmp_path / "frame3.pts", np.zeros((68, 2)))
    with pytest.raises(UsageError, match="named by frame index"):
        read_labelled_frames(tmp_path)
    with pytest.raises(UsageError, match=r"holds no \.pts files"):
        read_labelled_frames(_empty(tmp_path))


def _empty(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    return empty
