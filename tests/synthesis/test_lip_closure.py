"""Closures kept through GV, on a model whose lip gap is known in closed form."""

from types import SimpleNamespace

import numpy as np
import pytest

from synthesis.lip_closure import keep_closures, lip_gap_line


@pytest.fixture
def model():
    """Twelve inner-lip points, closed in the mean shape. Mode 0 drops the lower lip by 2 px per
    unit and has a standard deviation of 1.5, so the gap grows by 3 px per unit of the voice's
    parameters; mode 1 moves the whole mouth up and leaves the gap alone."""
    angles = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    mean = np.stack([20 * np.cos(angles), np.zeros(12)], 1) + [50, 80]
    drop, lift = np.zeros((12, 2)), np.zeros((12, 2))
    drop[7:12, 1] = 2.0  # the lower lip (points 7-11)
    lift[:, 1] = -1.0
    return SimpleNamespace(
        groups_={"lips_inner": list(range(12))},
        mean_shape_=mean,
        shape_modes_=np.stack([drop.ravel(), lift.ravel()]),
        mode_sd_=np.array([1.5, 1.0]),
    )


def test_the_gap_is_linear_in_the_parameters(model):
    offset, gradient = lip_gap_line(model)
    assert offset == pytest.approx(0.0)
    np.testing.assert_allclose(gradient, [3.0, 0.0])


def test_closures_of_plain_mlpg_are_kept_and_openings_of_gv_are_not_touched(model):
    plain = np.array([[0.1, 0.0], [0.1, 0.5], [2.0, 0.0]])  # gaps 0.3 (closed), 0.3, 6 (open)
    generated = np.array([[0.9, 0.2], [-0.5, 0.7], [2.6, -0.3]])  # gaps 2.7, -1.5 (crossed), 7.8
    kept = keep_closures(model, plain, generated)
    offset, gradient = lip_gap_line(model)
    gaps = offset + kept @ gradient
    np.testing.assert_allclose(gaps, [0.3, 0.3, 7.8])
    np.testing.assert_allclose(kept[:, 1], generated[:, 1])  # the least change: only along the gap
    np.testing.assert_allclose(kept[2], generated[2])


def test_no_lips_cross(model):
    plain = np.array([[3.0, 0.0]])  # open: GV's gap is kept, but never below zero
    generated = np.array([[-1.0, 0.0]])
    offset, gradient = lip_gap_line(model)
    assert offset + keep_closures(model, plain, generated) @ gradient == pytest.approx(0.0)
