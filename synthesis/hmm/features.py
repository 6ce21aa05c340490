"""Observation sequences for the HMMs: AAM parameters at the model's frame rate, with deltas.

Video frames are 40 ms apart at 25 fps, shorter than many phones split into five states, so the
parameters are interpolated to MODEL_RATE (5 ms frames, as in HMM speech synthesis) for modelling
and sampled back at the video's frame times after generation.
"""

from __future__ import annotations

import numpy as np

from synthesis.hmm.mlpg import DELTA, with_dynamics

MODEL_RATE = 200.0  # frames per second of the HMM streams


def to_model_rate(params: np.ndarray, fps: float, duration: float) -> np.ndarray:
    """Parameters at video frames (n, D) -> at model frames covering ``duration`` seconds (T, D)."""
    n = len(params)
    video_times = (np.arange(n) + 0.5) / fps
    frames = int(round(duration * MODEL_RATE))
    model_times = (np.arange(frames) + 0.5) / MODEL_RATE
    return np.stack([np.interp(model_times, video_times, params[:, d]) for d in range(params.shape[1])], axis=1)


def to_video_rate(params: np.ndarray, fps: float, n_frames: int) -> np.ndarray:
    """Model-rate parameters (T, D) sampled at the centres of ``n_frames`` video frames."""
    model_times = (np.arange(len(params)) + 0.5) / MODEL_RATE
    video_times = (np.arange(n_frames) + 0.5) / fps
    return np.stack([np.interp(video_times, model_times, params[:, d]) for d in range(params.shape[1])], axis=1)


def with_deltas(static: np.ndarray) -> np.ndarray:
    """[c, delta c] of shape (T, 2D), with MLPG's delta window and boundary rule."""
    return with_dynamics(static, DELTA)
