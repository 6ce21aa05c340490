import numpy as np
import pytest
from numpy.testing import assert_allclose

from synthesis.hmm.mlpg import DELTA_ACCELERATION, mlpg, mlpg_dense, window_matrix, with_dynamics


def random_inputs(rng, frames=60, dims=3):
    means = rng.standard_normal((frames, 2 * dims))
    variances = rng.uniform(0.05, 2.0, (frames, 2 * dims))
    return means, variances


def test_banded_solve_agrees_with_the_dense_solve(rng):
    means, variances = random_inputs(rng, 120, 4)
    assert_allclose(mlpg(means, variances), mlpg_dense(means, variances), atol=1e-8)


@pytest.mark.parametrize("frames", [1, 2, 3, 4])
def test_short_sequences(rng, frames):
    means, variances = random_inputs(rng, frames, 2)
    assert_allclose(mlpg(means, variances), mlpg_dense(means, variances), atol=1e-10)


def test_consistent_statics_and_deltas_are_returned_unchanged(rng):
    trajectory = np.cumsum(rng.standard_normal((50, 2)), axis=0)
    deltas = window_matrix(50) @ trajectory
    means = np.hstack([trajectory, deltas])
    variances = rng.uniform(0.1, 1.0, means.shape)
    assert_allclose(mlpg(means, variances), trajectory, atol=1e-9)


def test_vague_deltas_give_back_the_static_means(rng):
    means, variances = random_inputs(rng, 40, 2)
    variances[:, 2:] = 1e12
    assert_allclose(mlpg(means, variances), means[:, :2], atol=1e-9)


def test_confident_zero_deltas_smooth_a_step():
    """A step in the static means with zero-delta targets comes out as a smooth ramp."""
    frames = 40
    means = np.zeros((frames, 2))
    means[frames // 2 :, 0] = 1.0
    variances = np.ones((frames, 2))
    variances[:, 1] = 0.01
    out = mlpg(means, variances)[:, 0]
    assert np.all(np.diff(out) >= -1e-12)  # monotone
    assert np.abs(np.diff(out)).max() < 0.2  # no jump
    assert out[0] < 0.2 and out[-1] > 0.8
    assert out[-1] - out[0] > 0.6


def test_bad_inputs_name_the_problem():
    with pytest.raises(ValueError, match="must both be"):
        mlpg(np.zeros((5, 3)), np.ones((5, 3)))
    with pytest.raises(ValueError, match="> 0"):
        mlpg(np.zeros((5, 2)), np.zeros((5, 2)))


@pytest.mark.parametrize("frames", [1, 2, 3, 5, 90])
def test_deltas_and_accelerations_agree_with_the_dense_solve(rng, frames):
    """Speech's streams carry second derivatives too: the banded system with two windows is the
    dense least-squares solution."""
    dims = 3
    means = rng.standard_normal((frames, 3 * dims))
    variances = rng.uniform(0.05, 2.0, (frames, 3 * dims))
    assert_allclose(
        mlpg(means, variances, DELTA_ACCELERATION), mlpg_dense(means, variances, DELTA_ACCELERATION), atol=1e-9
    )


def test_consistent_dynamics_with_accelerations_are_returned_unchanged(rng):
    trajectory = np.cumsum(rng.standard_normal((40, 2)), axis=0)
    means = with_dynamics(trajectory, DELTA_ACCELERATION)
    assert means.shape == (40, 6)
    assert_allclose(means[5, 4:], trajectory[6] - 2 * trajectory[5] + trajectory[4])
    variances = rng.uniform(0.1, 1.0, means.shape)
    assert_allclose(mlpg(means, variances, DELTA_ACCELERATION), trajectory, atol=1e-9)


def test_windows_must_match_the_means():
    with pytest.raises(ValueError, match=r"\(T, 3 \* D\)"):
        mlpg(np.zeros((5, 4)), np.ones((5, 4)), DELTA_ACCELERATION)
