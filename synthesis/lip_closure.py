"""Closures kept through global-variance generation.

GV scales each AAM parameter's motion about its mean on its own (``synthesis.hmm.gv``), but a lip
closure is a particular combination of several lower-face modes: scaled one by one, the modes no
longer cancel where the lips meet, and /p b m/ come out parted (on the default voice the inner
lips' gap at the middle of bilabials was 1-2.7 px in the model frame with GV, 0.1-0.9 px without).
The inner-lip gap is linear in the parameters, so wherever plain MLPG's trajectory has the lips
(nearly) closed, the GV trajectory is moved by the least change of parameters that gives it the
same gap; elsewhere GV's wider openings stay. No frame's lips cross (a negative gap).
"""

from __future__ import annotations

import numpy as np

from synthesis.aam.model import AAM
from synthesis.pointsets import inner_lip_pairs

# Plain MLPG's gap (model-frame pixels) below which its closure is kept whole, and above which GV's
# gap is kept whole; in between, the two are blended.
CLOSED = 1.0
OPEN = 2.5


def lip_gap_line(aam: AAM) -> tuple[float, np.ndarray]:
    """The inner lips' mean vertical gap as ``offset + params @ gradient`` for parameters in units
    of each mode's standard deviation (as the voice's streams are).

    Returns
    -------
    offset : float
        The mean shape's gap (model-frame pixels).
    gradient : ndarray of shape (n_modes,)
    """
    inner = aam.groups_["lips_inner"]
    upper, lower = (np.array(side) for side in inner_lip_pairs(inner))
    mean_shape = aam.mean_shape_
    offset = float(np.mean(mean_shape[lower, 1] - mean_shape[upper, 1]))
    # shape_modes_ rows are (x0, y0, x1, y1, ...) displacements per unit of each parameter.
    modes_y = aam.shape_modes_[:, 1::2]
    gradient = (modes_y[:, lower] - modes_y[:, upper]).mean(axis=1) * aam.mode_sd_
    return offset, gradient


def keep_closures(aam: AAM, plain: np.ndarray, generated: np.ndarray) -> np.ndarray:
    """``generated`` (GV) with the inner-lip gap of ``plain`` (MLPG) where that closes the lips.

    Parameters
    ----------
    plain, generated : ndarray of shape (T, n_modes)
        Static trajectories in units of the modes' standard deviations.

    Returns
    -------
    ndarray of shape (T, n_modes)
    """
    if "lips_inner" not in aam.groups_:
        return generated
    offset, gradient = lip_gap_line(aam)
    norm = float(gradient @ gradient)
    if norm <= 0:
        return generated
    gap_plain = offset + plain @ gradient
    gap_generated = offset + generated @ gradient
    closed = np.clip((OPEN - gap_plain) / (OPEN - CLOSED), 0.0, 1.0)
    target = np.maximum(closed * gap_plain + (1 - closed) * gap_generated, 0.0)
    return generated + np.outer((target - gap_generated) / norm, gradient)
