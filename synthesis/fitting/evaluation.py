"""How fitting is measured: perturbed starts and errors relative to the inter-ocular distance.

The protocol follows the one menpofit's papers and benchmarks use, so figures compare: the mean
shape is aligned to the true shape by a similarity without rotation, then that alignment is
perturbed in scale, rotation and translation by Gaussian noise whose size is a fraction
``noise`` of the face (for ``noise=0.1``: scale sd 1.7%, rotation sd 6 degrees, translation sd
3.3% of the face's extent per axis). Errors are the mean point-to-point distance over the model's
vertices divided by the distance between the outer eye corners (the 300-W convention).
"""

from __future__ import annotations

import numpy as np

from synthesis.aam.procrustes import apply


def perturbed_start(mean: np.ndarray, truth: np.ndarray, rng: np.random.Generator, noise: float = 0.1) -> np.ndarray:
    """The mean shape placed on ``truth`` and perturbed.

    Parameters
    ----------
    mean : ndarray of shape (V, 2)
        The model's mean shape (any position and scale).
    truth : ndarray of shape (V, 2)
        The true vertices in the image.
    rng : numpy.random.Generator
    noise : float
        The perturbation's size (0.1 is menpofit's default).

    Returns
    -------
    ndarray of shape (V, 2)
    """
    placed = _align_without_rotation(mean, truth)
    centre = truth.mean(0)
    extent = np.ptp(truth, axis=0)
    scale = 1 + noise * (0.5 / 3) * rng.standard_normal()
    angle = np.deg2rad(noise * (180 / 3) * rng.standard_normal())
    shift = noise * (extent / 3) * rng.standard_normal(2)
    rotation = scale * np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    return (placed - centre) @ rotation.T + centre + shift


def _align_without_rotation(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """``source`` scaled and translated (not rotated) to fit ``target`` in the least-squares sense."""
    src = source - source.mean(0)
    dst = target - target.mean(0)
    scale = np.sum(src * dst) / np.sum(src**2)
    transform = np.array([[scale, 0.0, target.mean(0)[0]], [0.0, scale, target.mean(0)[1]]])
    return apply(transform, src)


def interocular(landmarks: np.ndarray, groups: dict) -> float:
    """Distance between the outer eye corners of one frame's landmarks (n_points, 2).

    The outer corner of each eye is the one of its two corners (the first and the middle point of
    the ring) that lies farther from the other eye.
    """
    left, right = np.asarray(groups["eye_left"]), np.asarray(groups["eye_right"])
    left_corners = landmarks[[left[0], left[len(left) // 2]]]
    right_corners = landmarks[[right[0], right[len(right) // 2]]]
    right_centre, left_centre = landmarks[right].mean(0), landmarks[left].mean(0)
    outer_left = left_corners[np.argmax(np.linalg.norm(left_corners - right_centre, axis=1))]
    outer_right = right_corners[np.argmax(np.linalg.norm(right_corners - left_centre, axis=1))]
    return float(np.linalg.norm(outer_left - outer_right))


def normalised_error(fitted: np.ndarray, truth: np.ndarray, iod: float) -> float:
    """Mean point-to-point distance (V, 2) vs (V, 2), as a fraction of the inter-ocular distance."""
    return float(np.linalg.norm(np.asarray(fitted) - np.asarray(truth), axis=1).mean() / iod)
