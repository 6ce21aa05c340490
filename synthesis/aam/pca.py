"""Principal component analysis by SVD, and the combined shape-appearance weighting."""

from __future__ import annotations

import numpy as np


def pca(data: np.ndarray, n_components: int | None = None, centre: bool = True):
    """Principal components of the rows of ``data``.

    Parameters
    ----------
    data : ndarray of shape (n_samples, n_features)
    n_components : int, optional
        At most min(n_samples - 1, n_features) are meaningful; default all of them.
    centre : bool
        Subtract the mean first.

    Returns
    -------
    mean : ndarray of shape (n_features,)
    components : ndarray of shape (n_components, n_features)
        Orthonormal rows, by decreasing variance; each sign fixed so its largest entry is positive.
    variances : ndarray of shape (n_components,)
    """
    data = np.asarray(data, float)
    mean = data.mean(0) if centre else np.zeros(data.shape[1])
    centred = data - mean
    _, singular, vt = np.linalg.svd(centred, full_matrices=False)
    limit = min(len(data) - (1 if centre else 0), data.shape[1])
    n = limit if n_components is None else min(n_components, limit)
    components = vt[:n]
    signs = np.sign(components[np.arange(n), np.argmax(np.abs(components), axis=1)])
    components = components * signs[:, None]
    variances = singular[:n] ** 2 / max(len(data) - 1, 1)
    return mean, components, variances


def shape_weight(shape_variance: float, appearance_variance: float) -> float:
    """Cootes et al.'s W_s = sqrt(total appearance variance / total shape variance), which puts
    shape (pixels of displacement) and appearance (intensity) on one scale."""
    if shape_variance <= 0:
        raise ValueError(f"{shape_variance=} must be > 0")
    return float(np.sqrt(max(appearance_variance, 1e-12) / shape_variance))
