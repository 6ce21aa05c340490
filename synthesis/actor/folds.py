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

from dataclasses import dataclass

import cv2
import numpy as np

from synthesis.actor.expression import ACTIONS, FACIAL_ACTIONS
from synthesis.actor.identity import Identity
from synthesis.image_quality import LUMA as IMAGE_LUMA

# The happy face's cheek raise and corner pull give full folds.
FULL_CHEEK_RAISE = FACIAL_ACTIONS["happy"]["cheek_raise"]
FULL_CORNER_UP = FACIAL_ACTIONS["happy"]["corner_up"]
MAX_FOLDS = 1.6  # an intensity above 1 deepens them further, up to this factor
LUMA = IMAGE_LUMA.astype(np.float32)


@dataclass(frozen=True)
class TextureLayer:
    """What an expression adds to the rest texture at full strength, stored only over the box
    where it is not zero (adding a whole frame for a few hundred pixels costs every frame).

    rows, cols : slice
        Where the layer lies in the rest texture.
    pixels : ndarray of shape (height, width, 3), float32
    """

    rows: slice
    cols: slice
    pixels: np.ndarray

    @classmethod
    def bounded(cls, layer: np.ndarray) -> TextureLayer:
        """The layer (ndarray of shape (size, size, 3)) cut to the box where it is not zero."""
        rows, cols = np.nonzero(np.abs(layer).sum(axis=-1) > 1e-3)
        if len(rows) == 0:
            return cls(slice(0, 0), slice(0, 0), np.zeros((0, 0, 3), np.float32))
        box = (slice(int(rows.min()), int(rows.max()) + 1), slice(int(cols.min()), int(cols.max()) + 1))
        return cls(box[0], box[1], np.ascontiguousarray(layer[box], np.float32))

    def full(self, size: int) -> np.ndarray:
        """The layer over the whole texture: ndarray of shape (size, size, 3), float32."""
        out = np.zeros((size, size, 3), np.float32)
        out[self.rows, self.cols] = self.pixels
        return out


def compose(rest: np.ndarray, weighted: list[tuple[float, TextureLayer]]) -> np.ndarray:
    """The rest texture (not modified) plus each layer times its amount; ``rest`` itself when
    there is nothing to add.

    Parameters
    ----------
    rest : ndarray of shape (size, size, 3), float32
    weighted : list of (float, TextureLayer)
    """
    if not weighted:
        return rest
    out = rest.copy()
    for amount, layer in weighted:
        out[layer.rows, layer.cols] += amount * layer.pixels
    return out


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
    cheek_mask : ndarray of shape (size, size), float32 in [0, 1]
    cheeks : ndarray of shape (size, size, 3), float32
        The cheeks' bulge: the shading of the raised cheeks, lighter on their apples.
        ``rest + folds + cheeks`` is the photograph.
    smile : TextureLayer
        What a full smile adds to the rest face: ``folds + cheeks``.
    """

    def __init__(self, identity: Identity, texture: np.ndarray, unit: float):
        self.mask = fold_mask(identity, unit)
        detail = texture - cv2.GaussianBlur(texture, (0, 0), 3.0 * unit)
        # Only the darker-than-skin detail is a fold; highlights and pores stay in the rest face.
        luma = detail @ LUMA
        dark = np.where(luma[..., None] < 0, detail, 0)
        self.folds = (self.mask[..., None] * dark).astype(np.float32)
        # The smile's raised cheeks: the photograph's shading at the scale of the cheek's bulge
        # (a band between about two and eight face units, both lighter and darker than the face
        # around it) over each cheek's apple; the folds are taken out first so they are not
        # counted twice.
        unfolded = texture - self.folds
        self.cheek_mask = cheek_mask(identity, unit)
        bulge = cv2.GaussianBlur(unfolded, (0, 0), 2.0 * unit) - cv2.GaussianBlur(unfolded, (0, 0), 8.0 * unit)
        self.cheeks = (self.cheek_mask[..., None] * bulge).astype(np.float32)
        self.rest = (unfolded - self.cheeks).astype(np.float32)
        self.smile = TextureLayer.bounded(self.folds + self.cheeks)

    def weighted_layers(self, actions: np.ndarray) -> list[tuple[float, TextureLayer]]:
        """The smile layer and its amount for one frame's facial actions (ndarray of shape
        (len(ACTIONS),)), or nothing for a face that does not smile."""
        amount = smile_amount(actions)
        return [(amount, self.smile)] if amount > 0 else []

    def texture(self, actions: np.ndarray) -> np.ndarray:
        """The texture for one frame's facial actions, with the smile and nothing else."""
        return compose(self.rest, self.weighted_layers(actions))


def smile_amount(actions: np.ndarray) -> float:
    """0 for a face that does not smile, 1 for the happy face, up to ``MAX_FOLDS`` beyond it."""
    cheek = actions[ACTIONS.index("cheek_raise")] / FULL_CHEEK_RAISE
    corners = actions[ACTIONS.index("corner_up")] / FULL_CORNER_UP
    return float(np.clip(0.6 * cheek + 0.4 * corners, 0, MAX_FOLDS))


def nasolabial_paths(identity: Identity, unit: float) -> list[np.ndarray]:
    """The two nasolabial folds as polylines from the nose wing down past the mouth corner.

    Returns
    -------
    list of two ndarray of shape (3, 2)
        Rest pixels, the face's right fold (image left) first.
    """
    points, group = identity.points, identity.group
    lips, nose = points[group("lips_outer")], points[group("nose_base")]
    centre_x = 0.5 * (lips[0, 0] + lips[8, 0])
    paths = []
    for corner, wing in ((lips[0], nose[0]), (lips[8], nose[-1])):
        out = np.array([np.sign(corner[0] - centre_x), 0.0])
        # Traced on the photograph: each fold leaves the cheek beside the nose wing, passes
        # about eight units outside the mouth corner and ends fifteen units below it.
        paths.append(
            np.array(
                [
                    wing + out * 12.0 * unit + [0, 1.0 * unit],
                    corner + out * 8.0 * unit + [0, 1.0 * unit],
                    corner + out * 12.0 * unit + [0, 15.0 * unit],
                ]
            )
        )
    return paths


def distance_from(identity: Identity, groups: tuple[str, ...]) -> np.ndarray:
    """Pixels from the nearest of the filled outlines of ``groups`` (0 inside them), over the
    identity's rest pixels: ndarray of shape (size, size), float32. Masks keep clear of features
    whose own outlines are dark or lit detail."""
    inside = np.zeros((identity.size, identity.size), np.uint8)
    for name in groups:
        outline = np.round(identity.points[identity.group(name)] * 16).astype(np.int32)
        cv2.fillPoly(inside, [outline], 255, cv2.LINE_8, 4)
    return cv2.distanceTransform(255 - inside, cv2.DIST_L2, 5)


def cheek_mask(identity: Identity, unit: float) -> np.ndarray:
    """Soft ellipses over the cheeks' apples (below each eye, beside the nose, above the
    nasolabial fold), clear of the nose, lips and eyes.

    Returns
    -------
    ndarray of shape (size, size), float32 in [0, 1]
    """
    size = identity.size
    points, group = identity.points, identity.group
    mask = np.zeros((size, size), np.float32)
    nose = points[group("nose_base")]
    for eye in (points[group("eye_left")], points[group("eye_right")]):
        centre = eye.mean(axis=0)
        side = np.sign(centre[0] - nose[:, 0].mean())
        apple = np.array([centre[0] + side * 2.0 * unit, 0.5 * (centre[1] + nose[:, 1].mean()) + 2.0 * unit])
        axes = (int(round(9.0 * unit * 16)), int(round(7.0 * unit * 16)))
        cv2.ellipse(mask, tuple(np.round(apple * 16).astype(int)), axes, 0, 0, 360, 1.0, -1, cv2.LINE_AA, 4)
    distance = distance_from(identity, ("lips_outer", "nose_base", "nose_bridge", "eye_left", "eye_right"))
    mask *= np.clip((distance - 2.0 * unit) / (2.0 * unit), 0, 1)
    return cv2.GaussianBlur(mask, (0, 0), 2.0 * unit).clip(0, 1)


def fold_mask(identity: Identity, unit: float) -> np.ndarray:
    """Soft masks along each nasolabial fold (from beside the nose wing to below the mouth
    corner), beside each eye's outer corner and along the crease out of each mouth corner, in the
    identity's rest pixels. The first two keep clear of the lips, nose and eyes, whose outlines
    are dark detail of their own."""
    size = identity.size
    points, group = identity.points, identity.group
    mask = np.zeros((size, size), np.float32)
    lips = points[group("lips_outer")]
    centre_x = 0.5 * (lips[0, 0] + lips[8, 0])
    width = max(int(round(5.0 * unit)), 1)
    for fold in nasolabial_paths(identity, unit):
        cv2.polylines(mask, [np.round(fold * 16).astype(np.int32)], False, 1.0, width, cv2.LINE_AA, 4)
    for eye, outer in ((points[group("eye_left")], 0), (points[group("eye_right")], 5)):
        side = np.sign(eye[outer, 0] - eye[:, 0].mean())
        centre = eye[outer] + np.array([side * 3.5 * unit, 0.5 * unit])
        axes = (int(round(2.5 * unit * 16)), int(round(3.5 * unit * 16)))
        cv2.ellipse(mask, tuple(np.round(centre * 16).astype(int)), axes, 0, 0, 360, 1.0, -1, cv2.LINE_AA, 4)
    distance = distance_from(identity, ("lips_outer", "nose_base", "eye_left", "eye_right"))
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
