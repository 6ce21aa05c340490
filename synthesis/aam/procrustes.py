"""Similarity alignment of landmark shapes (generalised Procrustes analysis)."""

from __future__ import annotations

import numpy as np


def similarity(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """The similarity transform that best maps ``src`` onto ``dst`` in the least-squares sense.

    Parameters
    ----------
    src, dst : ndarray of shape (n_points, 2)

    Returns
    -------
    ndarray of shape (2, 3)
        ``[[a, -b, tx], [b, a, ty]]``: scale times rotation, and translation.
    """
    src_c, dst_c = src - src.mean(0), dst - dst.mean(0)
    norm = np.sum(src_c**2)
    if norm == 0:
        raise ValueError("src shape has zero extent")
    a = np.sum(src_c * dst_c) / norm
    b = np.sum(src_c[:, 0] * dst_c[:, 1] - src_c[:, 1] * dst_c[:, 0]) / norm
    rot = np.array([[a, -b], [b, a]])
    t = dst.mean(0) - src.mean(0) @ rot.T
    return np.column_stack([rot, t])


def apply(transform: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a (2, 3) transform to points of shape (..., 2)."""
    return points @ transform[:, :2].T + transform[:, 2]


def invert(transform: np.ndarray) -> np.ndarray:
    """Inverse of a (2, 3) similarity (or any invertible affine) transform."""
    inv = np.linalg.inv(transform[:, :2])
    return np.column_stack([inv, -inv @ transform[:, 2]])


def generalised_procrustes(shapes: np.ndarray, n_iter: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Align shapes to their mean by similarity transforms.

    Parameters
    ----------
    shapes : ndarray of shape (n_shapes, n_points, 2)

    Returns
    -------
    mean : ndarray of shape (n_points, 2)
        In the scale and orientation of the first shape, centred at the first shape's centroid.
    transforms : ndarray of shape (n_shapes, 2, 3)
        For each shape, the transform taking the *mean* onto it (model frame -> image).
    """
    shapes = np.asarray(shapes, float)
    mean = shapes[0].copy()
    for _ in range(n_iter):
        aligned = np.stack([apply(similarity(s, mean), s) for s in shapes])
        # Fix the gauge (scale, orientation, position) to the previous estimate, so it cannot drift.
        new_mean = aligned.mean(0)
        new_mean = apply(similarity(new_mean, mean), new_mean)
        if np.allclose(new_mean, mean, atol=1e-6):
            mean = new_mean
            break
        mean = new_mean
    transforms = np.stack([similarity(mean, s) for s in shapes])
    return mean, transforms
