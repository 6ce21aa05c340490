"""Phone timings for recorded speech: align espeak-ng's speech of the transcript to the recording.

espeak-ng knows where its own phones are; dynamic time warping of mel-cepstra carries those
boundaries onto the recording. Cepstral mean and variance normalisation per utterance removes
most of the difference between a synthetic and a recorded voice (channel, pitch, loudness), and a
slope-constrained step pattern (speaking rates within a factor of two) keeps the path plausible.
Leading and trailing silence are found by energy and aligned as pauses, not warped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.fft import dct, rfft
from scipy.signal import resample_poly

FRAME_RATE = 100  # feature frames per second
SAMPLE_RATE = 16000
MIN_PHONE = 0.01  # seconds


def mfcc(audio: np.ndarray, sample_rate: int, n_mels: int = 26, n_ceps: int = 13) -> np.ndarray:
    """Mel-frequency cepstral coefficients, 25 ms windows every 10 ms.

    Parameters
    ----------
    audio : ndarray of shape (n_samples,)
    sample_rate : int

    Returns
    -------
    ndarray of shape (n_frames, n_ceps)
        ``n_frames = n_samples // (sample_rate / 100)``, frame k centred on 10 k ms + 5 ms.
    """
    signal = _at_rate(np.asarray(audio, float), sample_rate)
    hop, window = SAMPLE_RATE // FRAME_RATE, int(0.025 * SAMPLE_RATE)
    n_frames = len(signal) // hop
    if n_frames == 0:
        return np.zeros((0, n_ceps))
    # Pre-emphasis, then frames centred on each hop (padding by reflection at the ends).
    emphasised = np.append(signal[0], signal[1:] - 0.97 * signal[:-1])
    pad = window // 2
    padded = np.pad(emphasised, (pad, pad + window), mode="reflect")
    starts = np.arange(n_frames) * hop + hop // 2
    frames = padded[starts[:, None] + np.arange(window)[None, :]] * np.hamming(window)
    n_fft = 512
    power = np.abs(rfft(frames, n_fft, axis=1)) ** 2
    energies = power @ _mel_filters(n_mels, n_fft, SAMPLE_RATE).T
    return dct(np.log(energies + 1e-8), type=2, axis=1, norm="ortho")[:, :n_ceps]


def log_energy(audio: np.ndarray, sample_rate: int) -> np.ndarray:
    """Log energy (dB) of the same 10 ms frames as :func:`mfcc`: ndarray (n_frames,)."""
    signal = _at_rate(np.asarray(audio, float), sample_rate)
    hop = SAMPLE_RATE // FRAME_RATE
    n_frames = len(signal) // hop
    frames = signal[: n_frames * hop].reshape(n_frames, hop)
    return 10 * np.log10(np.mean(frames**2, axis=1) + 1e-3)


def _at_rate(signal: np.ndarray, sample_rate: int) -> np.ndarray:
    if sample_rate == SAMPLE_RATE:
        return signal
    divisor = np.gcd(int(sample_rate), SAMPLE_RATE)
    return resample_poly(signal, SAMPLE_RATE // divisor, int(sample_rate) // divisor)


def _mel_filters(n_mels: int, n_fft: int, sample_rate: int) -> np.ndarray:
    """Triangular mel filters: ndarray of shape (n_mels, n_fft // 2 + 1)."""

    def to_mel(hz):
        return 2595 * np.log10(1 + np.asarray(hz) / 700)

    def to_hz(mel):
        return 700 * (10 ** (np.asarray(mel) / 2595) - 1)

    edges = to_hz(np.linspace(to_mel(60), to_mel(sample_rate / 2 * 0.95), n_mels + 2))
    bins = np.fft.rfftfreq(n_fft, 1 / sample_rate)
    filters = np.zeros((n_mels, len(bins)))
    for m in range(n_mels):
        low, centre, high = edges[m : m + 3]
        rising = (bins - low) / (centre - low)
        falling = (high - bins) / (high - centre)
        filters[m] = np.clip(np.minimum(rising, falling), 0, None)
    return filters


def dtw_path(cost: np.ndarray) -> np.ndarray:
    """The minimum-cost monotonic path through a cost matrix, slopes between 1/2 and 2.

    Steps are (1, 1), (1, 2) and (2, 1), each charged the cost of every cell it passes (the
    symmetric, slope-constrained pattern of Sakoe & Chiba). Row i depends only on rows i-1 and
    i-2, so each row is one vectorised update.

    Parameters
    ----------
    cost : ndarray of shape (N, M)
        Local distances; the path runs from (0, 0) to (N - 1, M - 1).

    Returns
    -------
    ndarray of shape (L, 2), int
        The path's cells in order (both columns non-decreasing).
    """
    n, m = cost.shape
    if not (m <= 2 * n + 1 and n <= 2 * m + 1):
        raise ValueError(f"a {n} x {m} cost matrix has no path with slopes between 1/2 and 2")
    big = np.inf
    total = np.full((n, m), big)
    step = np.zeros((n, m), np.int8)  # 0: diagonal, 1: (1, 2), 2: (2, 1)
    total[0, 0] = cost[0, 0]
    for i in range(1, n):
        row = cost[i]
        candidates = np.full((3, m), big)
        candidates[0, 1:] = total[i - 1, :-1] + row[1:]
        candidates[1, 2:] = total[i - 1, :-2] + row[1:-1] + row[2:]
        if i >= 2:
            candidates[2, 1:] = total[i - 2, :-1] + cost[i - 1, 1:] + row[1:]
        choice = np.argmin(candidates, axis=0)
        total[i] = candidates[choice, np.arange(m)]
        step[i] = choice
    if not np.isfinite(total[-1, -1]):
        raise ValueError("no path reaches the end of the cost matrix")
    path = [(n - 1, m - 1)]
    i, j = n - 1, m - 1
    while (i, j) != (0, 0):
        kind = step[i, j]
        if kind == 0:
            i, j = i - 1, j - 1
        elif kind == 1:
            path.append((i, j - 1))
            i, j = i - 1, j - 2
        else:
            path.append((i - 1, j))
            i, j = i - 2, j - 1
        path.append((i, j))
    return np.array(path[::-1])


@dataclass(frozen=True)
class AlignedPhone:
    name: str
    start: float
    end: float


def align_phones(
    reference_audio: np.ndarray,
    reference_rate: int,
    reference_phones: list[tuple[str, float, float]],
    recorded_audio: np.ndarray,
    recorded_rate: int,
    silence_db: float = 35.0,
) -> list[AlignedPhone]:
    """Carry the reference's phone boundaries onto the recording.

    Parameters
    ----------
    reference_audio : ndarray of shape (n,)
        espeak-ng's speech of the transcript.
    reference_phones : list of (name, start, end)
        Its phones, seconds, contiguous; pauses are ``"_"``.
    recorded_audio : ndarray of shape (m,)
    silence_db : float
        Frames this far below the loudest are silence, for finding where speech starts and ends.

    Returns
    -------
    list of AlignedPhone
        The reference's phones, contiguous from 0 to the recording's end (pauses that end up
        with no time are left out).
    """
    ref_speech = _speech_span(log_energy(reference_audio, reference_rate), silence_db)
    rec_speech = _speech_span(log_energy(recorded_audio, recorded_rate), silence_db)
    ref_features = _normalised(mfcc(reference_audio, reference_rate)[slice(*ref_speech)])
    rec_features = _normalised(mfcc(recorded_audio, recorded_rate)[slice(*rec_speech)])
    path = dtw_path(_distances(ref_features, rec_features))
    # For every reference frame, the mean recorded frame it maps to: a monotonic time map.
    mapped = np.zeros(len(ref_features))
    np.add.at(mapped, path[:, 0], path[:, 1])
    mapped /= np.bincount(path[:, 0], minlength=len(ref_features))
    ref_duration = len(reference_audio) / reference_rate
    rec_duration = len(recorded_audio) / recorded_rate
    # Anchors of a piecewise-linear map from reference time to recording time: the silences
    # before and after speech stretch linearly, speech follows the warping path frame by frame.
    ref_times = np.concatenate(
        [
            [0.0, ref_speech[0] / FRAME_RATE],
            (ref_speech[0] + np.arange(len(mapped)) + 0.5) / FRAME_RATE,
            [ref_speech[1] / FRAME_RATE, ref_duration],
        ]
    )
    rec_times = np.concatenate(
        [
            [0.0, rec_speech[0] / FRAME_RATE],
            (rec_speech[0] + mapped + 0.5) / FRAME_RATE,
            [rec_speech[1] / FRAME_RATE, rec_duration],
        ]
    )
    rec_times = np.maximum.accumulate(np.clip(rec_times, 0, rec_duration))
    boundaries = np.interp([p[1] for p in reference_phones] + [reference_phones[-1][2]], ref_times, rec_times)
    boundaries[0], boundaries[-1] = 0.0, rec_duration
    # Every spoken phone keeps a minimal length, so the phone sequence is the transcript's.
    for k, (name, _, _) in enumerate(reference_phones):
        if name != "_":
            boundaries[k + 1] = max(boundaries[k + 1], boundaries[k] + MIN_PHONE)
    boundaries = np.minimum(boundaries, rec_duration)
    phones = [
        AlignedPhone(name, float(boundaries[k]), float(boundaries[k + 1]))
        for k, (name, _, _) in enumerate(reference_phones)
    ]
    return [p for p in phones if p.end > p.start]


def _speech_span(energy: np.ndarray, silence_db: float) -> tuple[int, int]:
    """First and one-past-last frame of speech."""
    loud = np.nonzero(energy > energy.max() - silence_db)[0]
    if not len(loud):
        return 0, len(energy)
    return int(loud[0]), int(loud[-1]) + 1


def _normalised(features: np.ndarray) -> np.ndarray:
    return (features - features.mean(0)) / (features.std(0) + 1e-8)


def _distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean distances between every row of ``a`` and of ``b``: ndarray (len(a), len(b))."""
    squared = np.sum(a**2, 1)[:, None] + np.sum(b**2, 1)[None, :] - 2 * a @ b.T
    return np.sqrt(np.maximum(squared, 0))


def onset_errors(truth: list[tuple[str, float]], aligned: list[tuple[str, float]]) -> np.ndarray:
    """Seconds between each phone's onset in an alignment and in the truth, for the phones the two
    sequences share.

    The sequences may differ (a dictionary's pronunciation against a synthesizer's), so they are
    matched first, as ``difflib`` matches them: consonants by name, any vowel with any vowel
    (aligners name vowels differently), pauses left out.

    Parameters
    ----------
    truth, aligned : list of (name, onset seconds)

    Returns
    -------
    ndarray of shape (n_matched,)
        ``aligned onset - true onset`` of each matched phone.
    """
    import difflib

    from synthesis.frontend.labels import is_pause, is_vowel
    from synthesis.frontend.phones import normalise_phone

    def spoken(phones):
        return [(n, t) for n, t in phones if not is_pause(n)]

    def token(name: str) -> str:
        return "vowel" if is_vowel(name) else normalise_phone(name)

    truth, aligned = spoken(truth), spoken(aligned)
    matcher = difflib.SequenceMatcher(a=[token(n) for n, _ in truth], b=[token(n) for n, _ in aligned], autojunk=False)
    errors = [aligned[b + k][1] - truth[a + k][1] for a, b, size in matcher.get_matching_blocks() for k in range(size)]
    return np.asarray(errors, float)
