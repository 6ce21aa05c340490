"""The photograph's smile folds: taken out of the rest face, given back with the smile.

The source photograph smiles: its nasolabial folds, the creases at the mouth corners and the
crow's feet are in its texture, so a face warped from it keeps them in every emotion, and neutral,
angry and sad look like a held-back smile. Here those folds are separated from the skin once, at
load time: inside soft masks along each fold, the texture's dark fine detail (its high-pass below
zero, at a scale of about three face units) is the fold; the rest face is the photograph without
it. Each frame adds the folds back in proportion to how much the face smiles (the cheek raise
and mouth-corner pull of its facial actions), so a smile deepens them as on a real face, with the
photograph's own shading rather than anything painted.
"""

from __future__ import annotations

import cv2
import numpy as np

from synthesis.actor.expression import ACTIONS, FACIAL_ACTIONS
from synthesis.actor.identity import Identity

# The happy face's cheek raise and corner pull give full folds.
FULL_CHEEK_RAISE = FACIAL_ACTIONS["happy"]["cheek_raise"]
FULL_CORNER_UP = FACIAL_ACTIONS["happy"]["corner_up"]
MAX_FOLDS = 1.6  # an intensity above 1 deepens them further, up to this factor


class SmileFolds:
    """Rest texture without the photograph's smile folds, and the folds as a layer.

    Parameters
    ----------
    identity : Identity
    texture : ndarray of shape (size, size, 3), float32
        The texture to separate (the renderer's, with the open mouth filled in).
    unit : float
        One face unit in pixels.

    Attributes
    ----------
    mask : ndarray of shape (size, size), float32 in [0, 1]
        Where folds are taken from.
    rest : ndarray of shape (size, size, 3), float32
    folds : ndarray of shape (size, size, 3), float32, darker than the skin around it
        ``rest + folds`` is the photograph.
    """

    def __init__(self, identity: Identity, texture: np.ndarray, unit: float):
        self.mask = fold_mask(identity, unit)
        detail = texture - cv2.GaussianBlur(texture, (0, 0), 3.0 * unit)
        # Only the darker-than-skin detail is a fold; highlights and pores stay in the rest face.
        luma = detail @ np.array([0.299, 0.587, 0.114], np.float32)
        dark = np.where(luma[..., None] < 0, detail, 0)
        self.folds = (self.mask[..., None] * dark).astype(np.float32)
        self.rest = (texture - self.folds).astype(np.float32)

    def texture(self, actions: np.ndarray) -> np.ndarray:
        """The texture for one frame's facial actions (ndarray of shape (len(ACTIONS),))."""
        amount = smile_amount(actions)
        if amount <= 0:
            return self.rest
        return self.rest + amount * self.folds


def smile_amount(actions: np.ndarray) -> float:
    """0 for a face that does not smile, 1 for the happy face, up to ``MAX_FOLDS`` beyond it."""
    cheek = actions[ACTIONS.index("cheek_raise")] / FULL_CHEEK_RAISE
    corners = actions[ACTIONS.index("corner_up")] / FULL_CORNER_UP
    return float(np.clip(0.6 * cheek + 0.4 * corners, 0, MAX_FOLDS))


def fold_mask(identity: Identity, unit: float) -> np.ndarray:
    """Soft masks along each nasolabial fold (from beside the nose wing to below the mouth
    corner), beside each eye's outer corner and along the crease out of each mouth corner, in the
    identity's rest pixels. The first two keep clear of the lips, nose and eyes, whose outlines
    are dark detail of their own."""
    size = identity.size
    points, group = identity.points, identity.group
    mask = np.zeros((size, size), np.float32)
    lips, nose = points[group("lips_outer")], points[group("nose_base")]
    centre_x = 0.5 * (lips[0, 0] + lips[8, 0])
    width = max(int(round(5.0 * unit)), 1)
    for corner, wing in ((lips[0], nose[0]), (lips[8], nose[-1])):
        out = np.array([np.sign(corner[0] - centre_x), 0.0])
        # Traced on the photograph: each fold leaves the cheek beside the nose wing, passes
        # about eight units outside the mouth corner and ends fifteen units below it.
        fold = np.array(
            [
                wing + out * 12.0 * unit + [0, 1.0 * unit],
                corner + out * 8.0 * unit + [0, 1.0 * unit],
                corner + out * 12.0 * unit + [0, 15.0 * unit],
            ]
        )
        cv2.polylines(mask, [np.round(fold * 16).astype(np.int32)], False, 1.0, width, cv2.LINE_AA, 4)
    for eye, outer in ((points[group("eye_left")], 0), (points[group("eye_right")], 5)):
        side = np.sign(eye[outer, 0] - eye[:, 0].mean())
        centre = eye[outer] + np.array([side * 3.5 * unit, 0.5 * unit])
        axes = (int(round(2.5 * unit * 16)), int(round(3.5 * unit * 16)))
        cv2.ellipse(mask, tuple(np.round(centre * 16).astype(int)), axes, 0, 0, 360, 1.0, -1, cv2.LINE_AA, 4)
    keep_clear = np.zeros((size, size), np.uint8)
    for name in ("lips_outer", "nose_base", "eye_left", "eye_right"):
        cv2.fillPoly(keep_clear, [np.round(points[group(name)] * 16).astype(np.int32)], 255, cv2.LINE_8, 4)
    distance = cv2.distanceTransform(255 - keep_clear, cv2.DIST_L2, 5)
    mask *= np.clip((distance - 1.5 * unit) / unit, 0, 1)
    # The creases that a smile draws out from each mouth corner along the lip line.
    for corner in (lips[0], lips[8]):
        out = np.array([np.sign(corner[0] - centre_x), 0.0])
        crease = np.array([corner - out * 0.5 * unit, corner + out * 5.0 * unit + [0, -0.5 * unit]])
        line = np.zeros_like(mask)
        cv2.polylines(
            line, [np.round(crease * 16).astype(np.int32)], False, 1.0, max(int(round(2 * unit)), 1), cv2.LINE_AA, 4
        )
        mask = np.maximum(mask, line)
    return cv2.GaussianBlur(mask, (0, 0), 1.0 * unit).clip(0, 1)
