"""Maximum-likelihood parameter generation (MLPG) with dynamic features.

Given per-frame Gaussian means and diagonal variances of static features and of their dynamic
features (first time derivatives, and for speech also second), MLPG finds the static trajectory c
maximising the likelihood of [c; delta c; delta^2 c]:

    (W^T P W) c = W^T P mu,      P = Sigma^-1 (diagonal),

where W stacks the identity (statics) and the windows. With windows of half-width 1,
W^T P W is symmetric positive definite with bandwidth 2, so each dimension is solved by a banded
Cholesky factorisation in O(T) (LAPACK ``dpbsv``).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dpbsv

# The windows of HTS: delta c_t = (c_{t+1} - c_{t-1}) / 2, delta^2 c_t = c_{t+1} - 2 c_t + c_{t-1}.
DELTA_WINDOW = np.array([-0.5, 0.0, 0.5])
ACCELERATION_WINDOW = np.array([1.0, -2.0, 1.0])
# The face's stream has statics and deltas (version 1 voices); speech has second derivatives too.
DELTA = (DELTA_WINDOW,)
DELTA_ACCELERATION = (DELTA_WINDOW, ACCELERATION_WINDOW)


def as_windows(windows) -> np.ndarray:
    """Windows as an array (W, 3): one 3-tap window (3,) or several (W, 3)."""
    windows = np.atleast_2d(np.asarray(windows, float))
    if windows.ndim != 2 or windows.shape[1] != 3 or len(windows) == 0:
        raise ValueError(f"windows of shape {windows.shape} must be 3-tap windows (W, 3)")
    return windows


def _check(means: np.ndarray, variances: np.ndarray, n_windows: int) -> tuple[np.ndarray, np.ndarray, int]:
    means, variances = np.asarray(means, float), np.asarray(variances, float)
    parts = 1 + n_windows
    if means.shape != variances.shape or means.ndim != 2 or means.shape[1] % parts:
        raise ValueError(f"means {means.shape} and variances {variances.shape} must both be (T, {parts} * D)")
    if np.any(variances <= 0) or not np.all(np.isfinite(variances)):
        raise ValueError("variances must be finite and > 0")
    return means, variances, means.shape[1] // parts


def mlpg(means: np.ndarray, variances: np.ndarray, windows=DELTA) -> np.ndarray:
    """The most likely static trajectory.

    Parameters
    ----------
    means : ndarray of shape (T, (1 + W) * D)
        Per frame: D static means, then D means per window.
    variances : ndarray of shape (T, (1 + W) * D)
        The matching diagonal variances (> 0).
    windows : ndarray of shape (W, 3) or (3,)
        The dynamic windows, each applied to frames t-1, t, t+1 (rows whose taps fall outside the
        sequence count as absent, as in HTS). Default: the delta window alone.

    Returns
    -------
    ndarray of shape (T, D)
    """
    bands, rhs = mlpg_system(means, variances, windows)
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


def _shift(x: np.ndarray, k: int) -> np.ndarray:
    """x_{t-k} with zeros outside the sequence (k > 0 looks back, k < 0 ahead)."""
    out = np.zeros_like(x)
    if k > 0:
        out[k:] = x[:-k]
    elif k < 0:
        out[:k] = x[-k:]
    else:
        out[:] = x
    return out


def mlpg_system(means: np.ndarray, variances: np.ndarray, windows=DELTA) -> tuple[np.ndarray, np.ndarray]:
    """MLPG's normal equations A c = b (A = W'PW, b = W'P mu), one banded system per dimension.

    Returns
    -------
    bands : ndarray of shape (D, 3, T)
        A in LAPACK's upper band storage: ``bands[d, 2 - k, t] = A[t - k, t]``.
    rhs : ndarray of shape (T, D)
    """
    windows = as_windows(windows)
    means, variances, dims = _check(means, variances, len(windows))
    frames = len(means)
    static_precision = 1.0 / variances[:, :dims]
    # Row t of a window's part of W has window[k] at column t + k - 1; rows whose taps fall outside
    # the sequence are dropped (their precision is zero), which is HTS's boundary rule.
    valid = np.ones((frames, 1))
    valid[0] = valid[-1] = 0.0
    if frames == 1:
        valid[:] = 0.0
    diag = static_precision.copy()
    upper1 = np.zeros((frames, dims))
    upper2 = np.zeros((frames, dims))
    rhs = means[:, :dims] * static_precision
    for index, (w_m1, w_0, w_p1) in enumerate(windows, start=1):
        columns = slice(index * dims, (index + 1) * dims)
        dp = valid / variances[:, columns]  # (T, D)
        dpm = dp * means[:, columns]
        # Window row t touches columns t-1, t, t+1 with weights w_m1, w_0, w_p1 and precision dp_t,
        # so column j collects dp_{j+1} w_m1 (row j+1), dp_j w_0 (row j) and dp_{j-1} w_p1 (row j-1).
        diag += _shift(dp, -1) * w_m1**2 + dp * w_0**2 + _shift(dp, 1) * w_p1**2
        upper1 += dp * w_m1 * w_0 + _shift(dp, 1) * w_0 * w_p1  # A[j-1, j]
        upper2 += _shift(dp, 1) * w_m1 * w_p1  # A[j-2, j]
        rhs += _shift(dpm, -1) * w_m1 + dpm * w_0 + _shift(dpm, 1) * w_p1
    bands = np.zeros((dims, 3, frames))
    bands[:, 2] = diag.T
    bands[:, 1, 1:] = upper1[1:].T
    bands[:, 0, 2:] = upper2[2:].T
    return bands, rhs


def window_matrix(frames: int, window: np.ndarray = DELTA_WINDOW) -> np.ndarray:
    """One window's dense (T, T) operator with HTS's boundary rule (edge rows zero)."""
    matrix = np.zeros((frames, frames))
    for t in range(1, frames - 1):
        matrix[t, t - 1 : t + 2] = window
    return matrix


def with_dynamics(static: np.ndarray, windows=DELTA) -> np.ndarray:
    """[c, w_1 c, ..., w_W c] of shape (T, (1 + W) D), with MLPG's windows and boundary rule."""
    static = np.asarray(static, float)
    return np.hstack([static] + [window_matrix(len(static), w) @ static for w in as_windows(windows)])


def mlpg_dense(means: np.ndarray, variances: np.ndarray, windows=DELTA) -> np.ndarray:
    """MLPG by a dense solve, O(T^3): the reference :func:`mlpg` is tested against."""
    windows = as_windows(windows)
    means, variances, dims = _check(means, variances, len(windows))
    frames = len(means)
    w = np.vstack([np.eye(frames)] + [window_matrix(frames, window) for window in windows])  # ((1+W)T, T)
    out = np.empty((frames, dims))
    for d in range(dims):
        columns = [d + part * dims for part in range(1 + len(windows))]
        mu = means[:, columns].T.ravel()
        precision = 1.0 / variances[:, columns].T.ravel()
        for part in range(1, 1 + len(windows)):  # each window's edge rows are absent
            precision[part * frames] = precision[(part + 1) * frames - 1] = 0.0
        a = w.T @ (precision[:, None] * w)
        out[:, d] = np.linalg.solve(a, w.T @ (precision * mu))
    return out
