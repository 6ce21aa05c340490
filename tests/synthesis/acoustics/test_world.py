import numpy as np
import pytest
from numpy.testing import assert_allclose

from synthesis.acoustics import world
from synthesis.acoustics.measures import (
    f0_rmse_cents,
    mel_cepstral_distortion,
    mel_cepstrum,
    voicing_error,
    warped_frequencies,
)

RATE = world.SAMPLE_RATE


def harmonic(f0: float, seconds: float, rate: int = RATE, harmonics: int = 12) -> np.ndarray:
    """A vowel-like signal: harmonics of ``f0`` falling 6 dB per octave, 0.1 s of silence each side."""
    t = np.arange(int(seconds * rate)) / rate
    wave = sum(np.sin(2 * np.pi * k * f0 * t) / k for k in range(1, harmonics + 1))
    quiet = np.zeros(int(0.1 * rate))
    return np.concatenate([quiet, 0.3 * wave / np.abs(wave).max(), quiet])


def test_the_vocoders_frames_are_the_models():
    from synthesis.hmm.features import MODEL_RATE

    assert world.FRAME_PERIOD_MS == 1000.0 / MODEL_RATE


def test_analysis_recovers_a_harmonic_signals_f0_within_one_percent():
    features = world.analyse(harmonic(150.0, 0.6), RATE)
    middle = slice(40, 120)  # inside the tone, clear of its onset and offset
    assert features.voiced[middle].all()
    assert_allclose(features.f0[middle], 150.0, rtol=0.01)
    assert not features.voiced[:10].any()  # the silence before it
    assert features.mcep.shape == (len(features), world.MCEP_ORDER)
    assert features.bap.shape == (len(features), len(world.BAND_EDGES) - 1)
    assert np.all(features.bap <= 0)


def test_analysis_then_synthesis_keeps_the_f0_and_the_length():
    features = world.analyse(harmonic(210.0, 0.5), RATE)
    audio = world.synthesise(features)
    assert audio.dtype == np.int16
    assert abs(len(audio) - len(features) * RATE / 200) <= RATE / 200
    again = world.analyse(audio, RATE)
    middle = slice(40, 100)
    assert_allclose(again.f0[middle], 210.0, rtol=0.01)


def test_other_sample_rates_are_resampled_first():
    at_16k = world.analyse(harmonic(180.0, 0.5, rate=16000), 16000)
    at_native = world.analyse(harmonic(180.0, 0.5), RATE)
    assert abs(len(at_16k) - len(at_native)) <= 1
    assert_allclose(at_16k.f0[40:90], 180.0, rtol=0.01)


def test_band_aperiodicity_round_trip_of_a_flat_aperiodicity():
    bins = world.fft_size() // 2 + 1
    flat = np.full((3, bins), 10 ** (-20 / 20))
    bap = world.band_aperiodicity(flat)
    assert_allclose(bap, -20.0)
    assert_allclose(world.decode_aperiodicity(bap, bins), flat)


def test_band_aperiodicity_is_each_bands_mean_in_db():
    bins = world.fft_size() // 2 + 1
    freqs = np.linspace(0, RATE / 2, bins)
    db = np.where(freqs < 1000, -40.0, -5.0)
    bap = world.band_aperiodicity(10 ** (db[None] / 20))
    assert_allclose(bap[0], [-40, -5, -5, -5, -5])


def test_fitted_pads_with_the_last_frame_and_cuts():
    features = world.analyse(harmonic(150.0, 0.3), RATE)
    longer = features.fitted(len(features) + 5)
    assert len(longer) == len(features) + 5
    assert_allclose(longer.mcep[-1], features.mcep[-1])
    assert len(features.fitted(10)) == 10


def test_mel_cepstrum_of_a_one_pole_filter_is_its_known_cepstrum():
    """Without warping, log|1 / (1 - a e^-jw)| has the cepstrum c_n = a^n / n (n >= 1), c_0 = 0."""
    a, bins = 0.6, 4097
    w = np.linspace(0, np.pi, bins)
    power = 1.0 / np.abs(1 - a * np.exp(-1j * w)) ** 2
    c = mel_cepstrum(power[None], order=8, alpha=0.0)[0]
    n = np.arange(1, 9)
    assert_allclose(c[1:], a**n / n, atol=1e-6)
    assert abs(c[0]) < 1e-6


def test_warping_is_the_all_pass_map_inverted():
    alpha = 0.455
    linear = warped_frequencies(9, alpha)
    forward = linear + 2 * np.arctan(alpha * np.sin(linear) / (1 - alpha * np.cos(linear)))
    assert_allclose(forward, np.linspace(0, np.pi, 9), atol=1e-12)
    assert np.all(np.diff(linear) > 0)


def test_distortion_and_pitch_measures_on_known_differences():
    a = np.zeros((4, 25))
    b = a.copy()
    b[:, 1] = 0.1
    assert mel_cepstral_distortion(a, a) == 0.0
    assert mel_cepstral_distortion(a, b) == pytest.approx(10 / np.log(10) * np.sqrt(2) * 0.1)
    b[:, 0] = 5.0  # energy is not counted
    assert mel_cepstral_distortion(a, b) == pytest.approx(10 / np.log(10) * np.sqrt(2) * 0.1)
    f0 = np.array([0, 100, 100, 200, 0])
    other = np.array([0, 200, 100, 0, 150])
    assert f0_rmse_cents(f0, other) == pytest.approx(np.sqrt((1200**2 + 0) / 2))
    assert voicing_error(f0, other) == pytest.approx(40.0)
    assert np.isnan(f0_rmse_cents(np.zeros(3), np.zeros(3)))


def test_dtw_finds_a_known_warp():
    from synthesis.acoustics.measures import dtw_path

    base = np.sin(np.linspace(0, 6, 40))[:, None]
    stretched = np.repeat(base, 2, axis=0)  # each frame twice
    path = dtw_path(base, stretched)
    assert tuple(path[0]) == (0, 0) and tuple(path[-1]) == (39, 79)
    assert np.all(np.diff(path, axis=0) >= 0)
    assert np.all(np.abs(base[path[:, 0], 0] - stretched[path[:, 1], 0]) < 1e-12)


def test_compare_is_zero_for_the_same_signal_and_names_a_pitch_shift():
    from synthesis.acoustics.measures import compare, measured

    tone = harmonic(150.0, 0.6)
    same = compare(measured(tone, RATE), measured(tone, RATE))
    assert same == {"mcd_db": 0.0, "f0_rmse_cents": 0.0, "vuv_error_pct": 0.0}
    higher = compare(measured(tone, RATE), measured(harmonic(150.0 * 2 ** (100 / 1200), 0.6), RATE))
    assert 90 < higher["f0_rmse_cents"] < 110  # a semitone


def test_subharmonic_frames_are_taken_as_unvoiced():
    f0 = np.array([0, 200, 210, 100, 190, 0, 205, 400, 220])
    cleaned = world.without_octave_errors(f0.astype(float))
    assert_allclose(cleaned, [0, 200, 210, 0, 190, 0, 205, 0, 220])
    assert not world.without_octave_errors(np.zeros(4)).any()
