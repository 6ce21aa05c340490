"""WORLD vocoder features at the HMMs' 5 ms frames (Morise et al. 2016, through ``pyworld``).

Per frame: a mel-cepstrum of the spectral envelope (CheapTrick, coded by WORLD's own spectral
coding: a DCT of the mel-warped log spectrum, ``MCEP_ORDER`` coefficients), log F0 with a voicing
flag (DIO refined by StoneMask; F0 lives on a multi-space distribution, so unvoiced frames have no log F0), and
band aperiodicities (D4C's aperiodicity averaged in dB over ``BAND_EDGES``).

DIO rather than Harvest: on the default actor's speech Harvest calls a fifth of the unvoiced
frames voiced (fricatives and closures given an F0 of 120-400 Hz), which the F0 model would learn
as pitch; where both call a frame voiced they agree to a few cents, and DIO is six times faster. The paper's voice has
45 mel-cepstral coefficients and 25 bands at 48 kHz; at 22.05 kHz 40 coefficients and five bands
(HTS's own choice below 48 kHz) carry what the band has.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

SAMPLE_RATE = 22050  # what the corpus, festival and espeak-ng speak at
# The HMMs' frame (synthesis.hmm.features.MODEL_RATE, 200 per second), stated here too so that the
# vocoder does not depend on the models built on it.
FRAME_PERIOD_MS = 5.0
MCEP_ORDER = 40
# Band edges in Hz for the aperiodicity: 0-1, 1-2, 2-4, 4-6 and 6 kHz to Nyquist.
BAND_EDGES = (0.0, 1000.0, 2000.0, 4000.0, 6000.0, SAMPLE_RATE / 2)
F0_FLOOR, F0_CEILING = 60.0, 500.0  # Hz: low men to high children
# CheapTrick's floor sets its FFT: 71 Hz (WORLD's default) gives 1024 points at 22.05 kHz, 60 Hz
# 2048, and synthesis costs in proportion (0.17 against 0.44 s for 11.5 s of speech); the envelope
# of a voice below 71 Hz is smoothed a little more, nothing else changes.
ENVELOPE_F0_FLOOR = 71.0
# Synthesis sums one minimum-phase response per pulse, each as long as its FFT; 512 points (23 ms at
# 22.05 kHz) hold a response of this voice's envelopes (40 mel-cepstral coefficients) and take half
# the time of analysis's 1024 (0.14 against 0.26 s for 11.5 s of speech), which is most of what the
# voice's own speech costs ``say``.
SYNTHESIS_FFT_SIZE = 512
APERIODICITY_FLOOR_DB = -60.0
# DIO halves the F0 now and then (at voicing edges, in low creaky stretches): on the default actor's
# speech 2.5% of voiced frames lie at 0.35-0.47 of their utterance's median and almost none between
# 0.6 and 0.65, nor above 1.5. Frames outside these bounds of the median are taken as unvoiced, so
# that no state learns a subharmonic as its pitch.
PLAUSIBLE_F0 = (0.6, 1.8)


@dataclass
class AcousticFeatures:
    """One utterance's vocoder parameters, T frames of 5 ms.

    Attributes
    ----------
    mcep : ndarray of shape (T, MCEP_ORDER)
    lf0 : ndarray of shape (T,)
        Natural log of F0 in Hz at voiced frames; unvoiced frames hold 0 and mean nothing.
    voiced : ndarray of shape (T,) of bool
    bap : ndarray of shape (T, n_bands) in dB (<= 0)
    """

    mcep: np.ndarray
    lf0: np.ndarray
    voiced: np.ndarray
    bap: np.ndarray

    def __len__(self) -> int:
        return len(self.lf0)

    @property
    def f0(self) -> np.ndarray:
        """F0 in Hz, 0 at unvoiced frames: ndarray (T,)."""
        return np.where(self.voiced, np.exp(self.lf0), 0.0)

    def fitted(self, frames: int) -> AcousticFeatures:
        """The same features cut or padded (with the last frame) to ``frames`` frames."""
        index = np.minimum(np.arange(frames), len(self) - 1)
        return AcousticFeatures(self.mcep[index], self.lf0[index], self.voiced[index], self.bap[index])


def to_float(audio: np.ndarray) -> np.ndarray:
    """int16 or float samples as float64 in [-1, 1)."""
    audio = np.asarray(audio)
    if audio.dtype == np.int16:
        return audio.astype(np.float64) / 32768.0
    return audio.astype(np.float64)


def resample(audio: np.ndarray, rate: int, target: int = SAMPLE_RATE) -> np.ndarray:
    """Float samples at ``target`` Hz (polyphase filter, the rates' ratio in lowest terms)."""
    from math import gcd

    from scipy.signal import resample_poly

    if rate == target:
        return audio
    common = gcd(int(rate), int(target))
    return resample_poly(audio, target // common, int(rate) // common)


def fft_size(rate: int = SAMPLE_RATE) -> int:
    import pyworld

    return pyworld.get_cheaptrick_fft_size(rate, ENVELOPE_F0_FLOOR)


def analyse(audio: np.ndarray, rate: int) -> AcousticFeatures:
    """WORLD features of a recording, resampled to ``SAMPLE_RATE`` first if need be.

    Parameters
    ----------
    audio : ndarray of shape (n,), int16 or float in [-1, 1)
    rate : int
        Its sample rate.
    """
    import pyworld

    x = np.ascontiguousarray(resample(to_float(audio), rate))
    f0, times = track_f0(x)
    envelope = pyworld.cheaptrick(x, f0, times, SAMPLE_RATE, f0_floor=ENVELOPE_F0_FLOOR)
    aperiodicity = pyworld.d4c(x, f0, times, SAMPLE_RATE, fft_size=fft_size())
    voiced = f0 > 0
    mcep = pyworld.code_spectral_envelope(envelope, SAMPLE_RATE, MCEP_ORDER)
    lf0 = np.where(voiced, np.log(np.where(voiced, f0, 1.0)), 0.0)
    return AcousticFeatures(mcep, lf0, voiced, band_aperiodicity(aperiodicity))


def track_f0(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """F0 in Hz (0 unvoiced) and frame times of float samples at SAMPLE_RATE: DIO, then StoneMask."""
    import pyworld

    f0, times = pyworld.dio(x, SAMPLE_RATE, f0_floor=F0_FLOOR, f0_ceil=F0_CEILING, frame_period=FRAME_PERIOD_MS)
    return without_octave_errors(pyworld.stonemask(x, f0, times, SAMPLE_RATE)), times


def without_octave_errors(f0: np.ndarray) -> np.ndarray:
    """F0 (Hz, 0 unvoiced) with frames outside ``PLAUSIBLE_F0`` times the voiced median unvoiced."""
    voiced = f0 > 0
    if not voiced.any():
        return f0
    median = np.median(f0[voiced])
    low, high = PLAUSIBLE_F0
    return np.where(voiced & (f0 >= low * median) & (f0 <= high * median), f0, 0.0)


def band_aperiodicity(aperiodicity: np.ndarray) -> np.ndarray:
    """D4C's aperiodicity (T, fft_size // 2 + 1), 0-1, as its mean in dB per band: (T, n_bands)."""
    db = 20 * np.log10(np.clip(aperiodicity, 10 ** (APERIODICITY_FLOOR_DB / 20), 1.0))
    freqs = np.linspace(0, SAMPLE_RATE / 2, aperiodicity.shape[1])
    bands = np.digitize(freqs, BAND_EDGES[1:-1])
    return np.stack([db[:, bands == b].mean(1) for b in range(len(BAND_EDGES) - 1)], axis=1)


def decode_aperiodicity(bap: np.ndarray, bins: int) -> np.ndarray:
    """Band aperiodicities in dB (T, n_bands) as a full aperiodicity (T, bins), interpolated
    linearly in dB between the bands' centres and held beyond them."""
    db = np.minimum(bap, 0.0) @ _interpolation(bins).T
    return 10 ** (np.maximum(db, APERIODICITY_FLOOR_DB) / 20)


@lru_cache(maxsize=4)
def _interpolation(bins: int) -> np.ndarray:
    """The linear interpolation from the bands' centres to ``bins`` frequencies as a matrix
    (bins, n_bands): row f holds the two weights of the centres either side of f."""
    centres = (np.asarray(BAND_EDGES[:-1]) + np.asarray(BAND_EDGES[1:])) / 2
    freqs = np.linspace(0, SAMPLE_RATE / 2, bins)
    return np.stack([np.interp(freqs, centres, np.eye(len(centres))[b]) for b in range(len(centres))], axis=1)


def synthesise(features: AcousticFeatures) -> np.ndarray:
    """A waveform from WORLD features: ndarray (len(features) * frame period,), int16 at SAMPLE_RATE."""
    import pyworld

    size = SYNTHESIS_FFT_SIZE
    envelope = pyworld.decode_spectral_envelope(np.ascontiguousarray(features.mcep, float), SAMPLE_RATE, size)
    aperiodicity = decode_aperiodicity(features.bap, size // 2 + 1)
    wave = pyworld.synthesize(
        np.ascontiguousarray(features.f0), envelope, np.ascontiguousarray(aperiodicity), SAMPLE_RATE, FRAME_PERIOD_MS
    )
    peak = np.abs(wave).max(initial=0.0)
    if peak > 0.99:  # an extrapolated expression can overshoot: scale rather than clip
        wave *= 0.99 / peak
    return np.round(wave * 32767).astype(np.int16)
