"""Weights of semantic modes (paper eqs. 4-7), and the greedy region modes of section 3.3.

A *stage* is a group of modes with the rule that computes their coefficients from a residual;
encoding runs the stages in order and subtracts each stage's reconstruction before the next.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse

from synthesis.aam.laplacian import laplacian_vector
from synthesis.aam.pca import pca

AVERAGE = "average"  # eq. (6): mean of the shape and the appearance projections
LAPLACIAN = "laplacian"  # eq. (7): as (6), with the shape projection in Laplacian coordinates
LEAST_SQUARES = "lstsq"  # the combined model's projection (exact for orthonormal combined modes)


def mode_weights(
    shape_residual: np.ndarray,
    appearance_residual: np.ndarray,
    shape_modes: np.ndarray,
    appearance_modes: np.ndarray,
    laplacian: sparse.csr_matrix | None = None,
) -> np.ndarray:
    """Coefficients of semantic modes by eq. (6), or eq. (7) when ``laplacian`` is given.

    c_i = 1/2 (s^T s_i / |s_i|^2 + a^T a_i / |a_i|^2), with s and s_i replaced by L(s) and L(s_i)
    for local modes such as blinking.

    Parameters
    ----------
    shape_residual : ndarray of shape (n, 2V)
        Mean-normalised shapes s - s0.
    appearance_residual : ndarray of shape (n, 3P)
    shape_modes : ndarray of shape (k, 2V)
    appearance_modes : ndarray of shape (k, 3P)
    laplacian : sparse matrix of shape (V, V), optional

    Returns
    -------
    ndarray of shape (n, k)
    """
    s, si = np.atleast_2d(shape_residual), np.atleast_2d(shape_modes)
    if laplacian is not None:
        s, si = laplacian_vector(laplacian, s), laplacian_vector(laplacian, si)
    a, ai = np.atleast_2d(appearance_residual), np.atleast_2d(appearance_modes)
    shape_part = s @ si.T / np.sum(si**2, axis=1)
    appearance_part = a @ ai.T / np.sum(ai**2, axis=1)
    return 0.5 * (shape_part + appearance_part)


@dataclass
class Stage:
    """Modes ``index`` of the model, with the rule for their coefficients.

    Attributes
    ----------
    rule : str
        ``average``, ``laplacian`` or ``lstsq``.
    shape_modes : ndarray of shape (k, 2V)
    appearance_modes : ndarray of shape (k, 3P)
    encoder : ndarray of shape (k, 2V + 3P), optional
        For ``lstsq``: the pseudo-inverse of the weighted, stacked modes.
    """

    rule: str
    shape_modes: np.ndarray
    appearance_modes: np.ndarray
    encoder: np.ndarray | None = None

    def coefficients(self, shape_residual, appearance_residual, shape_weight, laplacian=None) -> np.ndarray:
        """Coefficients of shape (n, k) for residuals of shape (n, 2V) and (n, 3P)."""
        if self.rule == LEAST_SQUARES:
            stacked = np.hstack([shape_weight * np.atleast_2d(shape_residual), np.atleast_2d(appearance_residual)])
            return stacked @ self.encoder.T
        lap = laplacian if self.rule == LAPLACIAN else None
        return mode_weights(shape_residual, appearance_residual, self.shape_modes, self.appearance_modes, lap)


def least_squares_stage(shape_modes: np.ndarray, appearance_modes: np.ndarray, shape_weight: float) -> Stage:
    """A stage whose coefficients minimise the weighted residual (the combined AAM's projection)."""
    stacked = np.hstack([shape_weight * shape_modes, appearance_modes])  # (k, D)
    return Stage(LEAST_SQUARES, shape_modes, appearance_modes, np.linalg.pinv(stacked.T))


def combined_modes(
    shapes: np.ndarray, appearances: np.ndarray, shape_weight: float, n_modes: int, centre: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Combined shape-appearance PCA (eqs. 1-2): one coefficient drives both parts of each mode.

    Returns
    -------
    shape_modes : ndarray of shape (k, 2V)
    appearance_modes : ndarray of shape (k, 3P)
    variances : ndarray of shape (k,)
    """
    stacked = np.hstack([shape_weight * shapes, appearances])
    _, components, variances = pca(stacked, n_modes, centre=centre)
    n_shape = shapes.shape[1]
    return components[:, :n_shape] / shape_weight, components[:, n_shape:], variances


def greedy_region_modes(
    shapes: np.ndarray,
    appearances: np.ndarray,
    shape_weight: float,
    shape_region_weights: np.ndarray,
    appearance_region_weights: np.ndarray,
    max_modes: list[int],
) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Region modes added greedily (section 3.3).

    At each step every region that has not reached its maximum proposes the first principal
    component of the remaining residual seen through its blending weights; the proposal that
    explains the most remaining variance is added, and the residual is deflated by it.

    Parameters
    ----------
    shapes : ndarray of shape (n, 2V)
        Residual shapes (pose and blink removed), zero-mean.
    appearances : ndarray of shape (n, 3P)
    shape_region_weights : ndarray of shape (R, 2V)
        Blending weight of each region at each shape coordinate; they sum to 1 over regions.
    appearance_region_weights : ndarray of shape (R, 3P)
    max_modes : list of int
        The maximum number of modes per region.

    Returns
    -------
    shape_modes : ndarray of shape (k, 2V)
    appearance_modes : ndarray of shape (k, 3P)
    region_of_mode : list of int
    """
    residual = np.hstack([shape_weight * shapes, appearances])
    weights = np.hstack([shape_region_weights, appearance_region_weights])  # (R, D)
    counts = [0] * len(max_modes)
    modes, owners = [], []
    while any(c < m for c, m in zip(counts, max_modes, strict=True)):
        best = None
        for region, limit in enumerate(max_modes):
            if counts[region] >= limit:
                continue
            _, components, _ = pca(residual * weights[region], 1, centre=False)
            direction = components[0]
            explained = float(np.sum((residual @ direction) ** 2))
            if best is None or explained > best[0]:
                best = (explained, region, direction)
        _, region, direction = best
        residual = residual - np.outer(residual @ direction, direction)
        counts[region] += 1
        modes.append(direction)
        owners.append(region)
    modes = np.array(modes)
    n_shape = shapes.shape[1]
    return modes[:, :n_shape] / shape_weight, modes[:, n_shape:], owners


def linear_blend(values: np.ndarray, boundary: float, half_width: float) -> np.ndarray:
    """Weights of the region below ``boundary``: 0 above the band, 1 below it, linear across it."""
    if half_width <= 0:
        return (values > boundary).astype(float)
    return np.clip((values - (boundary - half_width)) / (2 * half_width), 0, 1)
