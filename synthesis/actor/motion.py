"""Control curves over time: head motion in an emotion's style, and blinks."""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter1d

from synthesis.actor.expression import MotionStyle


def smooth_noise(n_frames: int, fps: float, tau: float, rng: np.random.Generator) -> np.ndarray:
    """Gaussian-filtered white noise with unit standard deviation (in expectation).

    Parameters
    ----------
    tau : float
        Correlation time in seconds (the filter's sigma is tau/2).

    Returns
    -------
    ndarray of shape (n_frames,)
    """
    sigma = max(tau * fps / 2, 0.5)
    pad = int(4 * sigma) + 1
    white = rng.standard_normal(n_frames + 2 * pad)
    smooth = gaussian_filter1d(white, sigma, mode="nearest")[pad : pad + n_frames]
    # The sd of unit white noise after a Gaussian filter of width sigma is (2 sqrt(pi) sigma)^-1/2.
    return smooth * np.sqrt(2 * np.sqrt(np.pi) * sigma)


def bump(times: np.ndarray, centre: float, width: float) -> np.ndarray:
    """A raised-cosine pulse of peak 1 and full width ``width`` seconds."""
    phase = np.clip((times - centre) / width, -0.5, 0.5)
    return 0.5 * (1 + np.cos(2 * np.pi * phase))


def head_motion(
    n_frames: int,
    fps: float,
    style: MotionStyle,
    stress_times: list[float],
    rng: np.random.Generator,
    speaking: np.ndarray | None = None,
) -> np.ndarray:
    """Head pose curves in an emotion's style.

    Parameters
    ----------
    stress_times : list of float
        Onsets of stressed syllables in seconds; each brings a nod.
    speaking : ndarray of shape (n_frames,), optional
        1 while speaking, 0 in pauses: sway is larger while speaking.

    Returns
    -------
    ndarray of shape (n_frames, 5)
        yaw, pitch, roll in degrees; dx, dy in pixels of a 256-pixel frame.
    """
    times = np.arange(n_frames) / fps
    activity = 0.6 + 0.4 * (speaking if speaking is not None else np.ones(n_frames))
    activity = gaussian_filter1d(activity.astype(float), max(0.2 * fps, 1))
    pose = np.zeros((n_frames, 5))
    for axis in range(3):
        pose[:, axis] = style.bias[axis] + style.sd[axis] * smooth_noise(n_frames, fps, style.tau, rng) * activity
    for onset in stress_times:
        strength = style.nod * rng.uniform(0.6, 1.2)
        # A nod: down on the stressed syllable, with a small rebound and a glance sideways.
        pose[:, 1] += strength * bump(times, onset + 0.08, 0.4)
        pose[:, 1] -= 0.35 * strength * bump(times, onset + 0.38, 0.4)
        pose[:, 0] += 0.3 * strength * rng.choice([-1, 1]) * bump(times, onset + 0.1, 0.5)
    # The body follows the head a little.
    pose[:, 3] = 0.18 * pose[:, 0] + 0.6 * smooth_noise(n_frames, fps, 2 * style.tau, rng)
    pose[:, 4] = 0.1 * pose[:, 1] + 0.4 * smooth_noise(n_frames, fps, 2 * style.tau, rng)
    return pose


def blink_shape(times: np.ndarray, onset: float, peak: float = 1.0) -> np.ndarray:
    """One blink: closing in 75 ms, closed for 25 ms, opening in 150 ms (opening is slower)."""
    t = times - onset
    closing = np.clip(t / 0.075, 0, 1)
    opening = np.clip(1 - (t - 0.1) / 0.15, 0, 1)
    shape = np.where(t < 0.075, closing, np.where(t < 0.1, 1.0, opening))
    shape = np.where((t < 0) | (t > 0.25), 0.0, shape)
    return peak * np.sin(0.5 * np.pi * shape) ** 2


def blink_curve(
    n_frames: int, fps: float, rate: float, rng: np.random.Generator, refractory: float = 0.9
) -> np.ndarray:
    """Blinks as a Poisson process of ``rate`` per second with a refractory gap.

    Returns
    -------
    ndarray of shape (n_frames,)
        Eyelid closure in [0, 1].
    """
    times = np.arange(n_frames) / fps
    duration = n_frames / fps
    curve = np.zeros(n_frames)
    t = rng.exponential(1 / rate) * 0.6
    while t < duration - 0.25:
        curve = np.maximum(curve, blink_shape(times, t, peak=rng.uniform(0.9, 1.0)))
        t += refractory + rng.exponential(1 / rate)
    return curve
