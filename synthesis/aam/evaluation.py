"""Measurements of how well an AAM's semantic modes are decoupled (paper Fig. 1, section 3)."""

from __future__ import annotations

import numpy as np

from synthesis.aam.model import AAM
from synthesis.corpus import Corpus
from synthesis.pointsets import inner_lip_pairs


def r_squared(features: np.ndarray, target: np.ndarray) -> float:
    """Coefficient of determination of an ordinary least-squares fit of ``target`` on ``features``
    (an intercept included).

    Parameters
    ----------
    features : ndarray of shape (n, k)
    target : ndarray of shape (n,)
    """
    design = np.column_stack([np.ones(len(target)), np.atleast_2d(features.T).T])
    coefficients, *_ = np.linalg.lstsq(design, target, rcond=None)
    residual = target - design @ coefficients
    total = np.sum((target - target.mean()) ** 2)
    return float(1 - np.sum(residual**2) / total) if total > 0 else 0.0


def encode_clips(model: AAM, corpus: Corpus, clips: list[dict]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Parameters of every frame of ``clips`` and their ground truth, concatenated.

    Returns
    -------
    params : ndarray of shape (n_frames, n_modes)
    truth : dict of str to ndarray
        ``yaw``, ``pitch``, ``eyelid_closure`` of shape (n_frames,).
    """
    params, yaw, pitch, closure = [], [], [], []
    for clip in clips:
        images, landmarks = corpus.frames(clip), corpus.landmarks(clip)
        params += [model.encode(img, points) for img, points in zip(images, landmarks, strict=True)]
        truth = corpus.truth(clip)
        yaw.append(truth["pose"][:, 0])
        pitch.append(truth["pose"][:, 1])
        closure.append(truth["eyelid_closure"])
    return np.array(params), {
        "yaw": np.concatenate(yaw),
        "pitch": np.concatenate(pitch),
        "eyelid_closure": np.concatenate(closure),
    }


def best_single_mode(params: np.ndarray, target: np.ndarray) -> tuple[int, float]:
    """The one parameter that predicts ``target`` best, and its R^2."""
    scores = [r_squared(params[:, [i]], target) for i in range(params.shape[1])]
    best = int(np.argmax(scores))
    return best, scores[best]


def lip_gap_change(model: AAM, mode: int, sds: float = 2.0) -> float:
    """Largest change of the mean inner-lip gap (pixels, in the image) when one parameter sweeps
    over +-``sds`` standard deviations from the mean face."""
    inner = model.groups_["lips_inner"]
    upper, lower = inner_lip_pairs(inner)
    gaps = []
    for value in np.linspace(-sds, sds, 9) * model.mode_sd_[mode]:
        params = np.zeros(model.n_modes)
        params[mode] = value
        points = model.landmarks(params)
        gaps.append(float(np.mean(points[lower, 1] - points[upper, 1])))
    return float(np.max(gaps) - np.min(gaps))


def region_leakage(model: AAM) -> dict[str, float]:
    """How far each region's modes move vertices that lie wholly in the other region.

    Returns the largest displacement (model-frame pixels per unit sd) of an upper-face vertex
    outside the blending band by any lower-face mode, and vice versa.
    """
    weights, _ = model.region_weights()
    lower_only, upper_only = weights[0] >= 1.0, weights[1] >= 1.0
    out = {"lower_modes_on_upper": 0.0, "upper_modes_on_lower": 0.0}
    for i, region in enumerate(getattr(model, "mode_regions_", [])):
        index = model.n_pose + model.n_blink + i
        move = np.linalg.norm(model.shape_modes_[index].reshape(-1, 2), axis=1) * model.mode_sd_[index]
        if region == 0:
            out["lower_modes_on_upper"] = max(out["lower_modes_on_upper"], float(move[upper_only].max(initial=0)))
        else:
            out["upper_modes_on_lower"] = max(out["upper_modes_on_lower"], float(move[lower_only].max(initial=0)))
    return out
