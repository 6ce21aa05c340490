import numpy as np
import pytest
from numpy.testing import assert_allclose

from synthesis.acoustics.world import MCEP_ORDER, AcousticFeatures
from synthesis.hmm.acoustic import SpeechModel, generate_speech, msd_mlpg, speech_observations
from synthesis.hmm.mlpg import DELTA_ACCELERATION, mlpg
from synthesis.hmm.training import audio_problem


def test_msd_generation_is_unvoiced_where_every_state_is():
    frames = 30
    means, variances = np.zeros((frames, 3)), np.ones((frames, 3))
    means[:, 0] = 5.0  # log F0 of 148 Hz, flat
    assert not msd_mlpg(means, variances, np.zeros(frames, bool)).any()
    voiced = np.zeros(frames, bool)
    voiced[10:20] = True
    out = msd_mlpg(means, variances, voiced)
    assert not out[~voiced].any()
    assert_allclose(out[voiced], 5.0)


def test_voiced_runs_do_not_pull_on_each_other():
    """Two voiced runs either side of an unvoiced gap are generated as HTS does: each as if alone."""
    frames = 40
    means = np.zeros((frames, 3))
    means[:15, 0], means[25:, 0] = 5.0, 5.6  # 5 -> 148 Hz, 5.6 -> 270 Hz
    means[:, 1:] = 0.0  # flat dynamics
    variances = np.full((frames, 3), 0.5)
    variances[:, 1:] = 0.01
    voiced = np.ones(frames, bool)
    voiced[15:25] = False
    out = msd_mlpg(means, variances, voiced)
    assert_allclose(out[:15], mlpg(means[:15], variances[:15], DELTA_ACCELERATION)[:, 0], atol=1e-9)
    assert_allclose(out[25:], mlpg(means[25:], variances[25:], DELTA_ACCELERATION)[:, 0], atol=1e-9)
    assert_allclose(out[:15], 5.0, atol=1e-9)
    assert_allclose(out[25:], 5.6, atol=1e-9)


def _state_means(frames: int, voiced_weight: float) -> dict:
    return {
        "mcep": (np.zeros((frames, 3 * MCEP_ORDER)), np.ones((frames, 3 * MCEP_ORDER))),
        "lf0": (np.tile([5.2, 0.0, 0.0], (frames, 1)), np.ones((frames, 3))),
        "vuv": (np.full((frames, 1), voiced_weight), np.ones((frames, 1))),
        "bap": (np.tile([-3.0] * 5 + [0.0] * 10, (frames, 1)), np.ones((frames, 15))),
    }


@pytest.mark.parametrize(("weight", "voiced"), [(0.2, False), (0.8, True)])
def test_the_voiced_weight_decides_voicing(weight, voiced):
    features = generate_speech(SpeechModel({}), _state_means(20, weight), np.ones(7), np.ones(20, bool), gv=False)
    assert features.voiced.all() == voiced and features.voiced.any() == voiced
    assert_allclose(features.f0, np.exp(5.2) if voiced else 0.0)
    assert features.mcep.shape == (20, MCEP_ORDER) and np.all(features.bap <= 0)


def test_log_f0_dynamics_run_through_the_unvoiced_frames():
    lf0 = np.array([0, 5.0, 5.2, 0, 0, 5.8, 6.0, 0])
    voiced = lf0 > 0
    features = AcousticFeatures(np.zeros((8, MCEP_ORDER)), lf0, voiced, np.zeros((8, 5)))
    obs = speech_observations(features)
    assert obs["lf0"].shape == (8, 3) and obs["mcep"].shape == (8, 3 * MCEP_ORDER)
    assert_allclose(obs["lf0"][:, 0], [5.0, 5.0, 5.2, 5.4, 5.6, 5.8, 6.0, 6.0])
    assert_allclose(obs["lf0"][3, 1], (5.6 - 5.2) / 2)  # delta on the interpolated track
    assert_allclose(obs["vuv"][:, 0], voiced)


def test_unusable_audio_is_named():
    rate = 22050
    t = np.arange(rate) / rate
    good = (3000 * np.sin(2 * np.pi * 200 * t)).astype(np.int16)
    assert audio_problem(good, rate, 1.0) is None
    assert "silent" in audio_problem((good // 1000).astype(np.int16), rate, 1.0)
    assert "clipped" in audio_problem(np.clip(good.astype(np.int32) * 20, -32768, 32767).astype(np.int16), rate, 1.0)
    assert "labels end at 1.50 s" in audio_problem(good, rate, 1.5)
    assert "empty" in audio_problem(np.zeros(0, np.int16), rate, 0.0)


def test_log_f0s_gv_scales_the_contour_and_raises_no_run_on_its_own():
    """GV on log F0 widens the MLPG contour about its mean to the target variance: every frame
    moves by the same factor, so a short run between unvoiced gaps gets no spike of its own."""
    from synthesis.hmm.gv import GlobalVariance, global_variance

    rng = np.random.default_rng(3)
    frames = 60
    means = np.zeros((frames, 3))
    means[:, 0] = 5.2 + 0.05 * np.sin(np.arange(frames) / 4) + 0.01 * rng.standard_normal(frames)
    variances = np.full((frames, 3), 0.01)
    voiced = np.ones(frames, bool)
    voiced[40:55] = False  # a 5-frame run at the end, cut off from the rest
    target = 0.1**2  # far wider than MLPG's
    model = GlobalVariance(np.log([[target]]), np.array([0.1]))
    lam = np.ones(1)
    plain = msd_mlpg(means, variances, voiced)
    widened = msd_mlpg(means, variances, voiced, model, lam)
    centre = plain[voiced].mean()
    factor = (widened[voiced] - centre) / (plain[voiced] - centre)
    assert_allclose(factor, factor[0], rtol=1e-6)  # one factor for every frame
    assert_allclose(global_variance(widened[voiced][:, None])[0], target, rtol=1e-6)
