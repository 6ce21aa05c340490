"""Objective comparisons of two speech signals, frame by frame (5 ms frames that line up).

The mel-cepstral distortion is taken on a frequency-warped cepstrum computed here from a power
spectral envelope (all-pass warping with ``alpha``, 0.455 at 22.05 kHz as SPTK's tables give),
not on the voice's own spectral coding, so the figure does not depend on how the model codes its
features.
"""

from __future__ import annotations

import numpy as np

MCD_ORDER = 24  # coefficients 1..24, c0 (energy) left out as is usual
WARPING_ALPHA = 0.455
MCD_CONSTANT = 10.0 / np.log(10.0) * np.sqrt(2.0)


def warped_frequencies(bins: int, alpha: float = WARPING_ALPHA) -> np.ndarray:
    """The linear frequencies (radians, 0..pi) that an all-pass warp of ``alpha`` maps onto an
    even grid of ``bins`` warped frequencies: ndarray (bins,)."""
    warped = np.linspace(0.0, np.pi, bins)
    # The inverse of omega~ = omega + 2 atan(alpha sin omega / (1 - alpha cos omega)) is the same
    # map with -alpha.
    return warped + 2 * np.arctan(-alpha * np.sin(warped) / (1 + alpha * np.cos(warped)))


def mel_cepstrum(envelope: np.ndarray, order: int = MCD_ORDER, alpha: float = WARPING_ALPHA) -> np.ndarray:
    """Mel-cepstra (c0..c_order) of power spectral envelopes.

    Parameters
    ----------
    envelope : ndarray of shape (T, bins)
        Power spectra from 0 to Nyquist (WORLD's CheapTrick).

    Returns
    -------
    ndarray of shape (T, order + 1): the cepstrum of the log amplitude on the warped axis.
    """
    envelope = np.maximum(np.asarray(envelope, float), 1e-20)
    bins = envelope.shape[1]
    linear = np.linspace(0.0, np.pi, bins)
    at = warped_frequencies(bins, alpha)
    log_amplitude = 0.5 * np.log(envelope)
    warped = np.stack([np.interp(at, linear, row) for row in log_amplitude])
    # The real cepstrum of an even spectrum sampled on [0, pi]: a cosine transform.
    n = 2 * (bins - 1)
    cepstrum = np.fft.irfft(warped, n=n, axis=1)[:, : order + 1]
    cepstrum[:, 1:] *= 2.0
    return cepstrum


def mel_cepstral_distortion(a: np.ndarray, b: np.ndarray) -> float:
    """Mean MCD in dB over frames of two mel-cepstra (T, order + 1), c0 left out."""
    diff = np.asarray(a, float)[:, 1:] - np.asarray(b, float)[:, 1:]
    return float(np.mean(MCD_CONSTANT * np.sqrt(np.sum(diff**2, axis=1))))


def f0_rmse_cents(f0_a: np.ndarray, f0_b: np.ndarray) -> float:
    """RMS difference in cents of two F0 tracks (Hz, 0 = unvoiced) over frames voiced in both
    (NaN when there are none)."""
    f0_a, f0_b = np.asarray(f0_a, float), np.asarray(f0_b, float)
    both = (f0_a > 0) & (f0_b > 0)
    if not both.any():
        return float("nan")
    cents = 1200 * np.log2(f0_a[both] / f0_b[both])
    return float(np.sqrt(np.mean(cents**2)))


def voicing_error(f0_a: np.ndarray, f0_b: np.ndarray) -> float:
    """Percentage of frames voiced in one track and unvoiced in the other."""
    return float(100 * np.mean((np.asarray(f0_a) > 0) != (np.asarray(f0_b) > 0)))


def speech_statistics(f0: np.ndarray) -> dict[str, float]:
    """An utterance's F0 level and range: mean and standard deviation of log2 F0 in semitones
    over voiced frames, and the mean in Hz."""
    voiced = np.asarray(f0, float)[np.asarray(f0) > 0]
    semitones = 12 * np.log2(voiced / 100.0)
    return {"f0_mean_hz": float(np.exp(np.mean(np.log(voiced)))), "f0_range_st": float(np.std(semitones))}


def measured(audio: np.ndarray, rate: int) -> tuple[np.ndarray, np.ndarray]:
    """What the measures compare, from a waveform: F0 in Hz (T,) and mel-cepstra (T, MCD_ORDER + 1)
    at 5 ms frames, by WORLD's DIO/StoneMask and CheapTrick on the signal as heard."""
    import pyworld

    from synthesis.acoustics.world import ENVELOPE_F0_FLOOR, SAMPLE_RATE, resample, to_float, track_f0

    x = np.ascontiguousarray(resample(to_float(audio), rate))
    f0, times = track_f0(x)
    envelope = pyworld.cheaptrick(x, f0, times, SAMPLE_RATE, f0_floor=ENVELOPE_F0_FLOOR)
    return f0, mel_cepstrum(envelope)


def compare(reference: tuple[np.ndarray, np.ndarray], test: tuple[np.ndarray, np.ndarray], path=None) -> dict:
    """MCD (dB), F0 RMSE (cents) and V/UV error (%) of ``test`` against ``reference``.

    Parameters
    ----------
    reference, test : (f0 (T,), mel-cepstra (T, order + 1)) as :func:`measured` gives
    path : ndarray of shape (n, 2) of int, optional
        Frame pairs (reference, test) to compare (a DTW path); default frame by frame over the
        shorter length.
    """
    (f0_a, mc_a), (f0_b, mc_b) = reference, test
    if path is None:
        n = min(len(f0_a), len(f0_b))
        path = np.stack([np.arange(n), np.arange(n)], axis=1)
    a, b = path[:, 0], path[:, 1]
    return {
        "mcd_db": mel_cepstral_distortion(mc_a[a], mc_b[b]),
        "f0_rmse_cents": f0_rmse_cents(f0_a[a], f0_b[b]),
        "vuv_error_pct": voicing_error(f0_a[a], f0_b[b]),
    }


def dtw_path(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The least-cost monotone alignment of two feature sequences (Euclidean frame distance, steps
    (1,0), (0,1), (1,1)): ndarray (n, 2) of frame pairs from (0, 0) to the two ends."""
    cost = np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(-1))
    n, m = cost.shape
    total = np.full((n + 1, m + 1), np.inf)
    total[0, 0] = 0.0
    for i in range(1, n + 1):
        row = total[i]
        previous = total[i - 1]
        diagonal_or_up = np.minimum(previous[:-1], previous[1:]) + cost[i - 1]
        # left moves within the row are sequential: a running minimum along it
        for j in range(1, m + 1):
            row[j] = min(diagonal_or_up[j - 1], row[j - 1] + cost[i - 1, j - 1])
    i, j, path = n, m, []
    while i > 0 and j > 0:
        path.append((i - 1, j - 1))
        step = np.argmin([total[i - 1, j - 1], total[i - 1, j], total[i, j - 1]])
        i, j = (i - 1, j - 1) if step == 0 else (i - 1, j) if step == 1 else (i, j - 1)
    return np.array(path[::-1])
