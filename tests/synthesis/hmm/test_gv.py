import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import minimize

from synthesis.hmm.gv import GlobalVariance, global_variance, gv_objective, mlpg_gv
from synthesis.hmm.mlpg import mlpg


def smooth_means(rng, frames, dims, deltas_sd=0.3):
    """State-like means: piecewise-constant statics with confident zero deltas, as a voice gives,
    so that MLPG's trajectory is smoother than its statics."""
    steps = rng.standard_normal((frames // 10 + 1, dims))
    statics = np.repeat(steps, 10, axis=0)[:frames]
    means = np.hstack([statics, np.zeros((frames, dims))])
    variances = np.hstack([np.full((frames, dims), 1.0), np.full((frames, dims), deltas_sd**2)])
    return means, variances


def test_gv_generation_reaches_the_optimum_of_its_objective(rng):
    """Against a direct numerical maximisation (BFGS on the objective evaluated densely)."""
    means, variances = smooth_means(rng, 40, 2)
    plain = mlpg(means, variances)
    target = np.log(global_variance(plain)) + np.log(2.0)  # ask for twice MLPG's variance
    spread = np.full(2, 0.05)
    ours = mlpg_gv(means, variances, target, spread, gv_weight=1.0, iterations=50)

    def negative(flat):
        return -gv_objective(flat.reshape(40, 2), means, variances, target, spread, gv_weight=1.0)

    reference = minimize(negative, plain.ravel(), method="BFGS", options={"gtol": 1e-10, "maxiter": 5000}).x
    assert gv_objective(ours, means, variances, target, spread, gv_weight=1.0) >= -negative(reference) - 1e-9
    assert_allclose(ours, reference.reshape(40, 2), atol=1e-4)


def test_the_generated_variance_meets_its_target(rng):
    means, variances = smooth_means(rng, 400, 3)
    plain = mlpg(means, variances)
    target_gv = 1.8 * global_variance(plain)
    generated = mlpg_gv(means, variances, np.log(target_gv), np.full(3, 0.01))
    ratio = global_variance(generated) / target_gv
    assert np.all(np.abs(ratio - 1) < 0.05), ratio
    assert np.all(global_variance(plain) / target_gv < 0.6)  # MLPG alone falls well short


def test_a_vague_gv_model_leaves_mlpg_alone(rng):
    means, variances = smooth_means(rng, 100, 2)
    plain = mlpg(means, variances)
    generated = mlpg_gv(means, variances, np.log(5 * global_variance(plain)), np.full(2, 1e9))
    assert_allclose(generated, plain, atol=1e-6)


def test_unmodelled_dimensions_keep_mlpgs_trajectory(rng):
    means, variances = smooth_means(rng, 200, 3)
    plain = mlpg(means, variances)
    target = np.log(2 * global_variance(plain))
    generated = mlpg_gv(means, variances, target, np.full(3, 0.01), modelled=np.array([True, False, True]))
    assert_allclose(generated[:, 1], plain[:, 1])
    assert np.all(np.abs(global_variance(generated)[[0, 2]] / np.exp(target[[0, 2]]) - 1) < 0.05)


def test_gv_over_chosen_frames_matches_a_direct_optimisation(rng):
    """With the GV taken over some frames only (speech, not pauses), against BFGS on the same
    objective."""
    means, variances = smooth_means(rng, 40, 2)
    frames = np.ones(40, bool)
    frames[:8] = frames[-6:] = False
    plain = mlpg(means, variances)
    target = np.log(global_variance(plain, frames)) + np.log(2.0)
    spread = np.full(2, 0.05)
    ours = mlpg_gv(means, variances, target, spread, gv_weight=1.0, iterations=50, gv_frames=frames)

    def negative(flat):
        return -gv_objective(flat.reshape(40, 2), means, variances, target, spread, gv_weight=1.0, gv_frames=frames)

    reference = minimize(negative, plain.ravel(), method="BFGS", options={"gtol": 1e-10, "maxiter": 5000}).x
    assert_allclose(ours, reference.reshape(40, 2), atol=1e-4)
    assert not np.allclose(global_variance(ours), global_variance(ours, frames))


def test_speech_frames_leave_out_the_pauses():
    from synthesis.hmm.gv import speech_frames

    assert speech_frames([2, 3, 0, 1], [True, False, False, True]).tolist() == [False, False, True, True, True, False]


def test_gv_keeps_the_trajectory_mean(rng):
    means, variances = smooth_means(rng, 200, 2)
    plain = mlpg(means, variances)
    generated = mlpg_gv(means, variances, np.log(2 * global_variance(plain)), np.full(2, 0.01))
    assert_allclose(generated.mean(0), plain.mean(0), atol=0.05)


def test_cluster_gv_interpolates_like_cat_means(rng):
    """Each emotion's lambda gives back its own mean log GV; mixtures combine them linearly."""
    n_emotions, dims = 3, 2
    weights = np.hstack([np.ones((n_emotions, 1)), rng.standard_normal((n_emotions, n_emotions))])
    scales = np.array([[1.0, 2.0], [3.0, 0.5], [0.2, 1.0]])
    trajectories, emotions = [], []
    for e in range(n_emotions):
        for _ in range(4):
            trajectories.append(rng.standard_normal((300, dims)) * np.sqrt(scales[e]))
            emotions.append(e)
    model = GlobalVariance.fit(trajectories, np.array(emotions), weights)
    for e in range(n_emotions):
        assert_allclose(np.exp(model.log_mean(weights[e])), scales[e], rtol=0.15)
    mix = 0.5 * weights[0] + 0.5 * weights[1]
    assert_allclose(model.log_mean(mix), 0.5 * (model.log_mean(weights[0]) + model.log_mean(weights[1])))
    assert np.all(model.log_variances >= 1e-2)


@pytest.mark.parametrize("frames", [1, 2])
def test_very_short_sequences_fall_back_to_mlpg(rng, frames):
    means, variances = smooth_means(rng, frames, 1)
    assert_allclose(mlpg_gv(means, variances, np.zeros(1), np.ones(1)), mlpg(means, variances))
