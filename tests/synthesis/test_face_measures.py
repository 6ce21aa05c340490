"""The face measures read from 68 points, on shapes with known answers."""

import numpy as np
import pytest

from synthesis.face_measures import (
    FaceMeasures,
    aligned_shapes,
    base_phone,
    clip_expression_features,
    phone_frames,
    silence_frames,
)


@pytest.fixture
def face(rng):
    """A face-like 68-point layout: eyes level, the mouth below, with a known inner-lip gap."""
    points = rng.uniform(-1, 1, (68, 2)) * 5 + [50, 60]
    points[36:42] = [30, 40] + rng.uniform(-2, 2, (6, 2))
    points[42:48] = [70, 40] + rng.uniform(-2, 2, (6, 2))
    points[36:42] -= points[36:42].mean(0) - [30, 40]  # eye centres exactly 40 px apart
    points[42:48] -= points[42:48].mean(0) - [70, 40]
    points[[61, 62, 63]] = [[45, 80], [50, 80], [55, 80]]
    points[[67, 66, 65]] = [[45, 86], [50, 86], [55, 86]]  # a 6 px gap
    points[0], points[16], points[30] = [10, 45], [90, 45], [53, 60]
    return points


def similar(points, angle_degrees, scale, shift):
    a = np.radians(angle_degrees)
    rotation = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return points @ rotation.T * scale + shift


def test_measures_of_a_known_face(face):
    measures = FaceMeasures.from_points(face[None])
    assert measures.lip_gap[0] == pytest.approx(6.0)
    assert measures.roll[0] == pytest.approx(0.0, abs=1e-9)
    assert measures.yaw[0] == pytest.approx(3 / 80)  # the nose tip 3 px right of the edges' midpoint
    assert (measures.position_x[0], measures.position_y[0]) == pytest.approx((50.0, 40.0))


def test_expression_measures_ignore_where_the_face_is_and_how_large(face):
    """Moving, scaling and tilting the face changes only position, roll and the pixel gap."""
    before = FaceMeasures.from_points(face[None])
    after = FaceMeasures.from_points(similar(face, 12.0, 2.0, [30, -5])[None])
    for name in ("yaw", "pitch", "brow_height", "eye_opening", "corner_height"):
        assert getattr(after, name)[0] == pytest.approx(getattr(before, name)[0], abs=1e-9), name
    assert after.roll[0] == pytest.approx(12.0)
    assert after.lip_gap[0] == pytest.approx(12.0)
    np.testing.assert_allclose(
        aligned_shapes(similar(face, 12.0, 2.0, [30, -5])[None]), aligned_shapes(face[None]), atol=1e-9
    )


def test_missed_frames_are_left_out_of_a_clips_features(face):
    points = np.stack([face, np.full((68, 2), np.nan), face + 0.5])
    features = clip_expression_features(points)
    assert np.all(np.isfinite(features)) and features.shape == (4 * 68 + 6,)


def test_phone_frames_and_silences():
    phones = [("_", 0.0, 0.2, -1), ("'b", 0.2, 0.3, 0), ("a", 0.3, 0.5, 0), ("m", 0.5, 0.6, 0), ("_", 0.6, 1.0, 0)]
    assert base_phone("'b") == "b"
    assert phone_frames(phones, 25, 25, ("b", "m")).tolist() == [6, 13]
    assert silence_frames(phones, 25, 25).tolist() == [0, 1, 2, 3, 4] + list(range(15, 25))
