"""The neutral face and the smile folds: a rest mouth that does not smile, folds that come with
the smile, measured on landmarks and on rendered pixels."""

import numpy as np
import pytest

from synthesis import EMOTIONS
from synthesis.actor.expression import mixed_actions
from synthesis.actor.folds import MAX_FOLDS, TextureLayer, compose, smile_amount
from synthesis.actor.render import ActorRenderer, FrameControls


@pytest.fixture(scope="module")
def renderer():
    return ActorRenderer(256)


def rest_controls(emotion: str, intensity: float = 1.0) -> FrameControls:
    return FrameControls(np.array([0, 0, 0, 1.0, 0]), np.eye(6)[EMOTIONS.index(emotion)] * intensity, 0.0, np.zeros(5))


def corner_height(renderer, emotion: str) -> float:
    """Mouth corners above the line where the lips meet, in face units (positive: a smile)."""
    _, points = renderer.render(rest_controls(emotion))
    lips_outer, lips_inner = renderer.identity.group("lips_outer"), renderer.identity.group("lips_inner")
    meeting = 0.5 * (points[lips_inner[3], 1] + points[lips_inner[9], 1])
    corners = 0.5 * (points[lips_outer[0], 1] + points[lips_outer[8], 1])
    return (meeting - corners) / renderer.rig.unit


def test_the_neutral_mouth_does_not_smile_and_each_emotion_has_its_own(renderer):
    heights = {e: corner_height(renderer, e) for e in EMOTIONS}
    assert heights["neutral"] <= 0  # the photograph's corners were 5.4 units above the line
    assert heights["sad"] < heights["angry"] < heights["neutral"] + 0.5
    assert heights["happy"] > heights["tender"] > heights["neutral"] + 1.5
    assert heights["happy"] > 3


def test_smile_amount_follows_the_cheeks_and_corners():
    amount = {e: smile_amount(mixed_actions(np.eye(6)[EMOTIONS.index(e)])) for e in EMOTIONS}
    assert amount["happy"] == pytest.approx(1.0)
    assert amount["neutral"] == amount["angry"] == amount["sad"] == amount["afraid"] == 0
    assert 0.2 < amount["tender"] < 0.6
    assert smile_amount(mixed_actions(np.eye(6)[EMOTIONS.index("happy")] * 2)) == MAX_FOLDS


def test_the_folds_are_the_photograph_minus_the_rest_face(renderer):
    folds = renderer.folds
    np.testing.assert_allclose(folds.rest + folds.folds + folds.cheeks, renderer.texture, atol=1e-3)
    np.testing.assert_allclose(folds.smile.full(renderer.size), folds.folds + folds.cheeks, atol=1e-3)
    luma = folds.folds @ np.array([0.299, 0.587, 0.114], np.float32)
    assert (luma <= 1e-3).all()  # only darker-than-skin detail is taken out
    assert (np.abs(folds.folds).sum(-1) > 0).mean() < 0.05  # and only along the folds
    lips = renderer.identity.points[renderer.identity.group("lips_outer")]
    x, y = np.round(lips[4]).astype(int)  # the middle of the upper lip's outline keeps its detail
    assert folds.mask[y, x] == 0


def test_a_smile_darkens_its_folds_on_the_rendered_face(renderer, monkeypatch):
    """The happy face's fold pixels are darker with the photograph's folds given back than the
    same face without them; the sad face does not smile and gets none."""
    mask = renderer.folds.mask > 0.5

    def fold_luma(emotion):
        return renderer.render(rest_controls(emotion))[0].astype(float).mean(-1)[mask].mean()

    happy, sad = fold_luma("happy"), fold_luma("sad")
    # The cheeks without the folds.
    monkeypatch.setattr(renderer.folds, "smile", TextureLayer.bounded(renderer.folds.cheeks))
    assert fold_luma("happy") - happy > 4  # 6.2 grey levels on the default identity
    assert fold_luma("sad") == pytest.approx(sad)


def test_the_photographs_cheek_bulge_is_taken_out_of_the_rest_face_and_given_back_by_a_smile(renderer):
    """The photograph's lit cheek apples (its smile's bulge) are lighter than the neutral face's
    and come back with the happy face's smile."""
    folds = renderer.folds
    apples = folds.cheek_mask > 0.8
    assert apples.sum() > 150  # two apples of over a hundred pixels each (254 on the default identity)
    luma = np.array([0.299, 0.587, 0.114], np.float32)
    photo, rest = (renderer.texture @ luma)[apples].mean(), (folds.rest @ luma)[apples].mean()
    assert photo - rest > 2  # the bulge's highlight
    happy = folds.texture(mixed_actions(np.eye(6)[EMOTIONS.index("happy")]))
    np.testing.assert_allclose((happy @ luma)[apples].mean(), photo, atol=0.05)
    lips = renderer.identity.points[renderer.identity.group("lips_outer")]
    x, y = np.round(lips.mean(axis=0)).astype(int)
    assert folds.cheek_mask[y, x] == 0  # the mouth keeps its own shading


def test_compose_adds_each_layer_in_its_box_and_leaves_the_rest_texture_alone():
    rest = np.full((6, 6, 3), 100.0, np.float32)
    layer = np.zeros((6, 6, 3), np.float32)
    layer[2:4, 1:3] = -10.0
    bounded = TextureLayer.bounded(layer)
    assert (bounded.rows, bounded.cols) == (slice(2, 4), slice(1, 3))
    np.testing.assert_array_equal(bounded.full(6), layer)
    out = compose(rest, [(0.5, bounded), (1.0, bounded)])
    np.testing.assert_allclose(out, rest + 1.5 * layer)
    assert (rest == 100).all()
    assert compose(rest, []) is rest
    assert TextureLayer.bounded(np.zeros((4, 4, 3), np.float32)).pixels.size == 0
