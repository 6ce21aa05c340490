"""Extending the spatial domain of a trained AAM (paper section 3.4, eq. 10)."""

from __future__ import annotations

import numpy as np


def extend_modes(extended: np.ndarray, coefficients: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """New modes for added vertices or pixels, from the existing model's coefficients.

    Solves [x_1 ... x_N] - x0 = [m_1 ... m_M] [c_1 ... c_N] in the least-squares sense (eq. 10),
    so the existing coefficients of the training images reconstruct the extended data and the
    existing model is left unchanged.

    Parameters
    ----------
    extended : ndarray of shape (N, D)
        The extended training data (shape coordinates or appearance values), one row per image.
    coefficients : ndarray of shape (N, M)
        The existing model's coefficients of the same images.

    Returns
    -------
    mean : ndarray of shape (D,)
    modes : ndarray of shape (M, D)
    """
    extended, coefficients = np.asarray(extended, float), np.asarray(coefficients, float)
    if len(extended) != len(coefficients):
        raise ValueError(f"{len(extended)} extended samples but {len(coefficients)} coefficient vectors")
    # A mean term, fitted jointly, absorbs the coefficients' offset from zero.
    design = np.hstack([np.ones((len(coefficients), 1)), coefficients])
    solution, *_ = np.linalg.lstsq(design, extended, rcond=None)
    return solution[0], solution[1:]
