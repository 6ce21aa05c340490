"""Expression lines (forehead, glabella) and stretch shading: known answers on small cases, and
their effect on rendered pixels against the same frame without them."""

import cv2
import numpy as np
import pytest

from synthesis import EMOTIONS
from synthesis.actor import render as render_module
from synthesis.actor.expression import mixed_actions
from synthesis.actor.folds import TextureLayer
from synthesis.actor.render import ActorRenderer, FrameControls, triangle_areas, triangle_orientation
from synthesis.actor.wrinkles import MAX_LINES, crease_strip, line_amounts, resample

LUMA = np.array([0.299, 0.587, 0.114])


@pytest.fixture(scope="module")
def renderer():
    return ActorRenderer(256)


def emotion(name: str, intensity: float = 1.0) -> np.ndarray:
    return np.eye(len(EMOTIONS))[EMOTIONS.index(name)] * intensity


def controls(name: str, jaw: float = 0.0) -> FrameControls:
    closure = 0.0 if jaw else 1.0
    return FrameControls(np.array([jaw, 0, 0, closure, 0]), emotion(name), 0.0, np.zeros(5))


def test_line_amounts_follow_the_brows():
    amounts = {e: line_amounts(mixed_actions(emotion(e))) for e in EMOTIONS}
    assert amounts["afraid"]["forehead_inner"] == pytest.approx(1.0)
    assert amounts["afraid"]["forehead_outer"] == pytest.approx(1.0)
    assert amounts["afraid"]["glabella"] == pytest.approx(0.5 * 1.8 / 3.0)  # brows together, not lowered
    assert amounts["angry"] == pytest.approx({"forehead_inner": 0, "forehead_outer": 0, "glabella": 1.0})
    assert amounts["sad"]["forehead_inner"] == pytest.approx(3.6 / 5.0)
    assert amounts["sad"]["forehead_outer"] == 0  # sad lowers the outer brows: lines in the middle only
    assert all(v == 0 for v in amounts["neutral"].values())
    assert line_amounts(mixed_actions(emotion("afraid", 3.0)))["forehead_inner"] == MAX_LINES


def test_resample_spaces_points_evenly_with_unit_normals():
    points, normals = resample(np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 5.0]]), 1.0)
    steps = np.hypot(*np.diff(points, axis=0).T)
    np.testing.assert_allclose(steps, steps.mean(), atol=0.5)
    assert steps.mean() == pytest.approx(15 / (len(points) - 1))
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0)
    np.testing.assert_allclose(normals[0], [0.0, 1.0], atol=1e-9)  # along +x, the normal is +y


def test_crease_strip_centres_the_groove_and_scales_it_to_one_grey_level():
    """A synthetic fold: a dark Gaussian groove 3 px off the traced path. The strip's middle row
    is the groove, and the mean groove's luma is -1."""
    size, unit = 96, 1.0
    folds = np.zeros((size, size, 3), np.float32)
    ys = np.arange(size, dtype=np.float32)[:, None]
    depth = np.linspace(20, 40, size, dtype=np.float32)[None, :]  # deeper to the right
    folds[...] = (-depth * np.exp(-(((ys - 51.0) / 1.2) ** 2)))[..., None] * np.array([1.0, 0.8, 0.7], np.float32)
    path = np.array([[20.0, 48.0], [70.0, 48.0], [80.0, 60.0]])  # the first segment runs 3 px above the groove
    strip = crease_strip(folds, [path], unit)
    profile = strip.mean(axis=1) @ LUMA
    middle = len(profile) // 2
    assert profile.argmin() == middle
    assert profile[middle] == pytest.approx(-1.0, abs=1e-5)
    assert (profile[[0, -1]] > -0.05).all()  # the strip reaches the skin on either side
    ratio = strip[middle].mean(axis=0)
    np.testing.assert_allclose(ratio / ratio[0], [1.0, 0.8, 0.7], atol=1e-3)  # the fold's own colour


def test_crease_strip_refuses_a_photograph_without_a_fold():
    with pytest.raises(ValueError, match="no crease"):
        crease_strip(np.zeros((64, 64, 3), np.float32), [np.array([[10.0, 10.0], [50.0, 10.0]])], 1.0)


def without_lines(renderer, monkeypatch):
    empty = {k: TextureLayer(v.rows, v.cols, np.zeros_like(v.pixels)) for k, v in renderer.lines.layers.items()}
    monkeypatch.setattr(renderer.lines, "layers", empty)


def darkening(renderer, monkeypatch, name: str) -> np.ndarray:
    """How much darker (grey levels) the rendered face is with its lines than without."""
    with_lines = renderer.render(controls(name))[0].astype(float) @ LUMA
    with monkeypatch.context() as patch:
        without_lines(renderer, patch)
        plain = renderer.render(controls(name))[0].astype(float) @ LUMA
    return plain - with_lines


def test_afraid_and_sad_line_the_forehead_and_angry_frowns(renderer, monkeypatch):
    points, group = renderer.identity.points, renderer.identity.group
    brows = np.concatenate([points[group("brow_left")], points[group("brow_right")]])
    u = renderer.rig.unit
    middle_x = points[group("nose_bridge"), 0].mean()
    forehead_rows = slice(int(brows[:, 1].min() - 12 * u), int(brows[:, 1].min()))
    afraid, sad, angry = (darkening(renderer, monkeypatch, e) for e in ("afraid", "sad", "angry"))
    # Lines are thin: a few pixels of the band several grey levels darker.
    assert (afraid[forehead_rows] > 4).sum() > 40
    assert (sad[forehead_rows] > 3).sum() > 15
    # Sad's lines are in the middle (inner brows only); afraid's reach out over the outer brows.
    middle_cols = slice(int(middle_x - 8 * u), int(middle_x + 8 * u))
    outer_cols = np.r_[: int(middle_x - 20 * u), int(middle_x + 20 * u) :]
    assert sad[forehead_rows][:, middle_cols].mean() > 4 * sad[forehead_rows][:, outer_cols].mean()
    assert afraid[forehead_rows][:, outer_cols].mean() > 2 * sad[forehead_rows][:, outer_cols].mean()
    # Angry: vertical lines between the inner brows, and no forehead lines.
    between = (
        slice(int(brows[:, 1].min()), int(brows[:, 1].max() + 6 * u)),
        slice(int(middle_x - 5 * u), int(middle_x + 5 * u)),
    )
    assert (angry[between] > 4).sum() > 8
    assert (angry[forehead_rows] > 1).sum() < 5
    assert np.abs(darkening(renderer, monkeypatch, "neutral")).max() == 0
    assert darkening(renderer, monkeypatch, "happy").min() >= 0  # lines only ever darken


def test_lines_stay_off_the_fringe(renderer):
    hair = renderer.identity.points[renderer.identity.group("hair")]
    layer = renderer.lines.layers["forehead_outer"]
    full = layer.full(renderer.size)
    # The fringe's underside: just below the hairline's top points, where hair meets forehead.
    fringe = cv2.cvtColor(np.clip(renderer.folds.rest, 0, 255).astype(np.uint8), cv2.COLOR_RGB2LAB)[..., 0] < 120
    assert np.abs(full[fringe]).max() < 1.0
    assert len(hair) > 0


def test_triangle_areas_known_answer():
    vertices = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 3.0], [4.0, 3.0]])
    np.testing.assert_allclose(triangle_areas(vertices, np.array([[0, 1, 2], [1, 3, 2]])), [6.0, 6.0])


def test_an_open_jaw_brightens_stretched_skin_and_darkens_compressed_skin(renderer, monkeypatch):
    rest = FrameControls(np.zeros(5), emotion("neutral"), 0.0, np.zeros(5))
    vertices, _, face_frame = renderer.controls_to_shape(rest)
    np.testing.assert_allclose(
        renderer._stretch_shading(face_frame, renderer.warp.triangle_map(vertices)), 1.0, atol=1e-5
    )
    open_jaw = controls("neutral", jaw=0.9)
    vertices, _, face_frame = renderer.controls_to_shape(open_jaw)
    index = renderer.warp.triangle_map(vertices)
    ratio = triangle_areas(face_frame, renderer.identity.triangles) / renderer._rest_areas
    ratio[~renderer._skin] = 1.0
    per_pixel = np.append(ratio, 1.0)[index]
    shaded = renderer.render(open_jaw)[0].astype(float) @ LUMA
    monkeypatch.setattr(render_module, "STRETCH_SHADING", 0.0)
    flat = renderer.render(open_jaw)[0].astype(float) @ LUMA
    change = shaded - flat
    assert (per_pixel > 1.25).sum() > 50 and (per_pixel < 0.8).sum() > 50
    assert change[per_pixel > 1.25].mean() > 2
    assert change[per_pixel < 0.8].mean() < -2
    assert np.abs(change[per_pixel == 1.0]).mean() < 0.5  # unstretched skin keeps its light


@pytest.mark.parametrize("pose", [(20, 0), (-20, 0), (0, 12), (25, 8)])
def test_triangles_a_turned_head_folds_over_are_painted_over(renderer, pose):
    """A turned head folds a few thin triangles at the jaw line inside out; drawn in their usual
    order they showed a dotted line of background across the cheek (13 pixels at yaw +20)."""
    yaw, pitch = pose
    frame_controls = FrameControls(np.zeros(5), emotion("neutral"), 0.0, np.array([yaw, pitch, 0, 0, 0.0]))
    vertices, _, _ = renderer.controls_to_shape(frame_controls)
    triangles = renderer.identity.triangles
    flipped = np.flatnonzero((triangle_orientation(vertices, triangles) != renderer._rest_orientation) & renderer._skin)
    assert len(flipped) > 0  # the case this guards against
    index = renderer._triangle_map(vertices)
    assert not np.isin(index, flipped).any()
    assert (index >= 0).all()  # and nothing is left uncovered
    # Apart from the flipped triangles, every pixel keeps the triangle the usual order gives it.
    usual = renderer.warp.triangle_map(vertices)
    kept = ~np.isin(usual, flipped)
    assert (index[kept] == usual[kept]).mean() > 0.999
