"""Maximum-likelihood parameter generation (MLPG) with delta features.

Given per-frame Gaussian means and diagonal variances of static features and their first time
derivatives, MLPG finds the static trajectory c maximising the likelihood of [c; delta c]:

    (W^T P W) c = W^T P mu,      P = Sigma^-1 (diagonal),

where W stacks the identity (statics) and the delta window. With a window of half-width 1,
W^T P W is symmetric positive definite with bandwidth 2, so each dimension is solved by a banded
Cholesky factorisation in O(T) (LAPACK ``dpbsv``).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dpbsv

# The delta window of HTS: delta c_t = (c_{t+1} - c_{t-1}) / 2.
DELTA_WINDOW = np.array([-0.5, 0.0, 0.5])


def _check(means: np.ndarray, variances: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    means, variances = np.asarray(means, float), np.asarray(variances, float)
    if means.shape != variances.shape or means.ndim != 2 or means.shape[1] % 2:
        raise ValueError(f"means {means.shape} and variances {variances.shape} must both be (T, 2 * D)")
    if np.any(variances <= 0) or not np.all(np.isfinite(variances)):
        raise ValueError("variances must be finite and > 0")
    return means, variances, means.shape[1] // 2


def mlpg(means: np.ndarray, variances: np.ndarray, window: np.ndarray = DELTA_WINDOW) -> np.ndarray:
    """The most likely static trajectory.

    Parameters
    ----------
    means : ndarray of shape (T, 2 * D)
        Per frame: D static means, then D delta means.
    variances : ndarray of shape (T, 2 * D)
        The matching diagonal variances (> 0).
    window : ndarray of shape (3,)
        The delta window, applied to frames t-1, t, t+1 (frames outside the sequence count as
        absent, as in HTS).

    Returns
    -------
    ndarray of shape (T, D)
    """
    bands, rhs = mlpg_system(means, variances, window)
    frames, dims = rhs.shape
    # The dimensions' systems are independent: laid end to end they are one banded system whose
    # blocks do not touch (each block's first upper-band entries are zero), solved in one LAPACK
    # call (dpbsv, banded Cholesky) instead of one call per dimension.
    _, solution, info = dpbsv(stacked_bands(bands), rhs.T.ravel(), lower=0, overwrite_ab=1, overwrite_b=0)
    if info != 0:
        raise np.linalg.LinAlgError(f"MLPG system of dimension {(info - 1) // frames} is not positive definite")
    return solution.reshape(dims, frames).T.copy()


def stacked_bands(bands: np.ndarray) -> np.ndarray:
    """Per-dimension band matrices (D, 3, T) as one block-diagonal band matrix (3, D * T)."""
    return np.ascontiguousarray(bands.transpose(1, 0, 2).reshape(3, -1))


def mlpg_system(
    means: np.ndarray, variances: np.ndarray, window: np.ndarray = DELTA_WINDOW
) -> tuple[np.ndarray, np.ndarray]:
    """MLPG's normal equations A c = b (A = W'PW, b = W'P mu), one banded system per dimension.

    Returns
    -------
    bands : ndarray of shape (D, 3, T)
        A in LAPACK's upper band storage: ``bands[d, 2 - k, t] = A[t - k, t]``.
    rhs : ndarray of shape (T, D)
    """
    means, variances, dims = _check(means, variances)
    window = np.asarray(window, float)
    if window.shape != (3,):
        raise ValueError(f"window of shape {window.shape} must have 3 taps")
    frames = len(means)
    static_precision = 1.0 / variances[:, :dims]
    delta_precision = 1.0 / variances[:, dims:]
    delta_mean = means[:, dims:]
    # Row t of the delta part of W has window[k] at column t + k - 1; rows whose taps fall outside
    # the sequence are dropped (their precision is zero), which is HTS's boundary rule.
    valid = np.ones((frames, 1))
    valid[0] = valid[-1] = 0.0
    if frames == 1:
        valid[:] = 0.0
    dp = delta_precision * valid  # (T, D)
    w_m1, w_0, w_p1 = window

    def shift(x, k):
        """x_{t-k} with zeros outside the sequence (k > 0 looks back, k < 0 ahead)."""
        out = np.zeros_like(x)
        if k > 0:
            out[k:] = x[:-k]
        elif k < 0:
            out[:k] = x[-k:]
        else:
            out[:] = x
        return out

    # Delta row t touches columns t-1, t, t+1 with weights w_m1, w_0, w_p1 and precision dp_t, so
    # column j collects dp_{j+1} w_m1 (row j+1), dp_j w_0 (row j) and dp_{j-1} w_p1 (row j-1).
    dpm = dp * delta_mean
    diag = static_precision + shift(dp, -1) * w_m1**2 + dp * w_0**2 + shift(dp, 1) * w_p1**2
    upper1 = dp * w_m1 * w_0 + shift(dp, 1) * w_0 * w_p1  # A[j-1, j]
    upper2 = shift(dp, 1) * w_m1 * w_p1  # A[j-2, j]
    rhs = means[:, :dims] * static_precision + shift(dpm, -1) * w_m1 + dpm * w_0 + shift(dpm, 1) * w_p1
    bands = np.zeros((dims, 3, frames))
    bands[:, 2] = diag.T
    bands[:, 1, 1:] = upper1[1:].T
    bands[:, 0, 2:] = upper2[2:].T
    return bands, rhs


def delta_matrix(frames: int, window: np.ndarray = DELTA_WINDOW) -> np.ndarray:
    """The dense (T, T) delta operator with HTS's boundary rule (edge rows zero)."""
    matrix = np.zeros((frames, frames))
    for t in range(1, frames - 1):
        matrix[t, t - 1 : t + 2] = window
    return matrix


def mlpg_dense(means: np.ndarray, variances: np.ndarray, window: np.ndarray = DELTA_WINDOW) -> np.ndarray:
    """MLPG by a dense solve, O(T^3): the reference :func:`mlpg` is tested against."""
    means, variances, dims = _check(means, variances)
    frames = len(means)
    w = np.vstack([np.eye(frames), delta_matrix(frames, window)])  # (2T, T)
    out = np.empty((frames, dims))
    for d in range(dims):
        mu = np.concatenate([means[:, d], means[:, dims + d]])
        precision = 1.0 / np.concatenate([variances[:, d], variances[:, dims + d]])
        precision[frames] = precision[-1] = 0.0  # edge delta rows are absent
        a = w.T @ (precision[:, None] * w)
        out[:, d] = np.linalg.solve(a, w.T @ (precision * mu))
    return out
