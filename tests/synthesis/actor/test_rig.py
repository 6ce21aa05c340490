"""The rig and the head model on the default identity."""

import numpy as np
import pytest

from synthesis import EMOTIONS
from synthesis.actor.expression import ACTIONS, mixed_actions
from synthesis.actor.face3d import rotation_matrix
from synthesis.actor.render import ActorRenderer, FrameControls


@pytest.fixture(scope="module")
def renderer():
    return ActorRenderer(256)


def controls(visemes=(0, 0, 0, 0, 0), emotion="neutral", blink=0.0, pose=(0, 0, 0, 0, 0)):
    weights = np.eye(6)[EMOTIONS.index(emotion)]
    return FrameControls(np.array(visemes, float), weights, blink, np.array(pose, float))


def test_rest_shape_has_the_mouth_closed(renderer):
    assert renderer.rig.lip_gap(renderer.rig.rest) == pytest.approx(0, abs=1e-9)


def test_the_jaw_opens_on_its_hinge_arc(renderer):
    """The lower lip drops as the sine of the jaw's angle (14 units at jaw = 1, the upper lip
    lifting 8% of that) and rises back by its versine: the gap is not linear in the opening."""
    rig = renderer.rig
    openings = np.array([0.2, 0.4, 0.8, 1.2])
    gaps = [rig.lip_gap(rig.deform(np.array([j, 0, 0, 0, 0.0]), np.zeros(len(ACTIONS)), 0)[0]) for j in openings]
    angle = 0.45  # JAW_ANGLE, radians at jaw = 1
    drop = np.sin(openings * angle) / np.sin(angle)
    rise = (1 - np.cos(openings * angle)) / (1 - np.cos(angle))
    expected = 14 * rig.unit * 1.08 * drop - 1.2 * rig.unit * rise
    np.testing.assert_allclose(gaps, expected, rtol=1e-6)
    assert gaps[2] / gaps[1] < 1.95  # twice the opening, less than twice the gap


def test_the_jaw_line_narrows_as_the_chin_swings_back(renderer):
    rig = renderer.rig
    edge = renderer.identity.group("face_edge")
    closed, _ = rig.deform(np.zeros(5), np.zeros(len(ACTIONS)), 0)
    opened, _ = rig.deform(np.array([1.0, 0, 0, 0, 0]), np.zeros(len(ACTIONS)), 0)
    width = lambda shape: shape[edge[11], 0] - shape[edge[5], 0]  # noqa: E731
    assert width(opened) < width(closed)


def test_a_smile_flattens_rounding_and_anger_presses_closed_lips(renderer):
    rig = renderer.rig
    happy = mixed_actions(np.eye(6)[EMOTIONS.index("happy")])
    angry = mixed_actions(np.eye(6)[EMOTIONS.index("angry")])
    lips = renderer.identity.group("lips_outer")

    def mouth_width(visemes, actions):
        shape, _ = rig.deform(np.array(visemes, float), actions, 0)
        return shape[lips[8], 0] - shape[lips[0], 0]

    neutral_round = mouth_width([0.2, 1, 0, 0, 0], np.zeros(len(ACTIONS))) - mouth_width(
        np.zeros(5), np.zeros(len(ACTIONS))
    )
    happy_round = mouth_width([0.2, 1, 0, 0, 0], happy) - mouth_width(np.zeros(5), happy)
    assert happy_round > 0.7 * neutral_round  # rounding narrows the smiling mouth less (less negative)

    def red_margin(actions):
        shape, _ = rig.deform(np.array([0.1, 0, 0, 1.0, 0]), actions, 0)
        return shape[lips[12], 1] - shape[lips[4], 1]  # lower outer to upper outer, mid-mouth

    assert red_margin(angry) < red_margin(np.zeros(len(ACTIONS))) - 0.3 * rig.unit


def test_closure_overrides_the_jaw(renderer):
    rig = renderer.rig
    shape, _ = rig.deform(np.array([0.5, 0, 0, 1.0, 0]), np.zeros(len(ACTIONS)), 0)
    assert rig.lip_gap(shape) == pytest.approx(0, abs=1e-9)


def test_blink_closes_the_eyes(renderer):
    rig = renderer.rig
    open_shape, _ = rig.deform(np.zeros(5), np.zeros(len(ACTIONS)), 0)
    closed, _ = rig.deform(np.zeros(5), np.zeros(len(ACTIONS)), 1.0)
    assert rig.eye_aperture(open_shape) > 4 * rig.unit
    assert rig.eye_aperture(closed) == pytest.approx(0, abs=1e-9)


def test_happy_raises_and_sad_lowers_the_mouth_corners(renderer):
    rig = renderer.rig
    corners = rig.lo[[0, 8]]

    def corner_y(emotion):
        shape, _ = rig.deform(np.zeros(5), mixed_actions(np.eye(6)[EMOTIONS.index(emotion)]), 0)
        return shape[corners, 1].mean()

    assert corner_y("happy") < corner_y("neutral") - 3 * rig.unit
    assert corner_y("sad") > corner_y("neutral") + 3 * rig.unit


def test_rotation_matrices_are_rotations():
    for angles in [(10, 0, 0), (0, -20, 5), (30, 15, -10)]:
        r = rotation_matrix(*angles)
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(r) == pytest.approx(1)


def test_yaw_moves_the_nose_more_than_the_face_edge(renderer):
    """Depth parallax: rotation changes the projected shape, not just its position."""
    ident = renderer.identity
    at_rest, _, _ = renderer.controls_to_shape(controls())
    turned, _, _ = renderer.controls_to_shape(controls(pose=(15, 0, 0, 0, 0)))
    nose_tip = ident.group("nose_bridge")[-1]
    cheek_edge = ident.group("face_edge")[[2, 14]]
    nose_shift = turned[nose_tip, 0] - at_rest[nose_tip, 0]
    edge_shift = np.abs(turned[cheek_edge, 0] - at_rest[cheek_edge, 0]).mean()
    assert nose_shift > 1.4 * edge_shift
    # the projected face narrows on one side and not the other: its shape changed
    width_rest = at_rest[ident.group("face_edge")[14], 0] - at_rest[nose_tip, 0]
    width_turned = turned[ident.group("face_edge")[14], 0] - turned[nose_tip, 0]
    assert width_turned < 0.85 * width_rest


def test_shading_follows_pose(renderer):
    head = renderer.head
    np.testing.assert_allclose(head.shading((0, 0, 0)), 1, atol=1e-5)
    turned = head.shading((25, 0, 0))
    on_head = head.head_mask > 0.9
    assert np.abs(turned[on_head] - 1).mean() > 0.03
    # off the head nothing changes
    np.testing.assert_allclose(turned[head.head_mask == 0], 1)


def test_render_returns_frame_and_landmarks(renderer):
    frame, landmarks = renderer.render(controls((0.6, 0, 0, 0, 0), "happy", 0.0, (5, -3, 2, 1, 0)))
    assert frame.shape == (256, 256, 3) and frame.dtype == np.uint8
    assert landmarks.shape == (renderer.identity.n_points, 2)
    assert (landmarks >= 0).all() and (landmarks < 256).all()


def test_open_mouth_shows_a_dark_cavity_and_closed_mouth_none(renderer):
    ident = renderer.identity

    def mouth_darkness(jaw):
        frame, points = renderer.render(controls((jaw, 0, 0, 0, 0)))
        inner = points[ident.group("lips_inner")]
        centre = inner.mean(0).round().astype(int)
        patch = frame[centre[1] - 1 : centre[1] + 2, centre[0] - 6 : centre[0] + 7].astype(float)
        return patch.mean()

    assert mouth_darkness(0.9) < 0.6 * mouth_darkness(0.0)
