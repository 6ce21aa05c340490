"""Static teeth (paper section 3.5): one fixed texture per row, displaced with a vertex.

Each row is displaced with a virtual vertex at its centre: horizontally it follows the mouth
corners (which share the teeth's depth, so head rotation moves them alike), vertically the upper
row follows the nose base (the skull) and the lower row the chin (the jaw). Both rows are cut out
of the training frame whose mouth is widest open. They are drawn over a dark cavity, inside the
inner lips only (the lips stay in front), over the face's own texture of the mouth.

How much of the teeth shows follows how far the lips are apart (:meth:`StaticTeeth.opacity`):
nothing while they are closed or barely parted, where the face's texture of the mouth is the lips
meeting, and the teeth wholly from a wide opening. Drawn at every opening, the cavity and the
rows of one frame made a dark rim around a narrow mouth that the recordings do not have (held-out
frames rendered back: SSIM inside the mouth 0.44, against 0.81 with the fade).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np

from synthesis.aam.procrustes import invert, similarity
from synthesis.pointsets import inner_lip_pairs

# The inner-lip gap at which the teeth begin to show, and over which they fade in fully, as
# fractions of the nose-to-chin height of the frame the teeth were cut from (so that a model of
# any frame size fades alike; about 5 px each at 256 x 256).
FADE_START = 0.09
FADE_WIDTH = 0.09


@dataclass
class StaticTeeth:
    """Teeth sprites in the model frame.

    Attributes
    ----------
    sprites : ndarray of shape (2, h, w, 4), float32
        Upper and lower rows as RGBA over the model frame, as they were in the source frame.
    anchors : ndarray of shape (2, 2)
        The virtual vertices' positions in the source frame (model frame).
    anchor_vertices : (int, int, int, int)
        Model vertex indices: two mouth corners (x), the nose base centre (upper y), the chin (lower y).
    cavity : ndarray of shape (3,)
        RGB of the mouth's interior.
    lips_inner : list of int
    """

    sprites: np.ndarray
    anchors: np.ndarray
    anchor_vertices: tuple[int, int, int, int]
    cavity: np.ndarray
    lips_inner: list[int]

    @classmethod
    def from_frames(cls, model, sample) -> StaticTeeth:
        groups = model.groups_
        inner = groups["lips_inner"]
        upper_lip, lower_lip = inner_lip_pairs(inner)
        shapes = sample.landmarks[:, model.point_index_]
        normalised = np.stack([model.to_model_frame(s) for s in shapes])
        gaps = (normalised[:, lower_lip, 1] - normalised[:, upper_lip, 1]).mean(1)
        j = int(np.argmax(gaps))
        to_image = similarity(model.mean_shape_, shapes[j])
        width, height = model.reference_.size
        image = cv2.warpAffine(
            sample.images[j].astype(np.float32),
            invert(to_image),
            (width, height),
            flags=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_REPLICATE,
        )
        shape = normalised[j]
        mask = np.zeros((height, width), np.uint8)
        cv2.fillPoly(mask, [np.round(shape[inner] * 16).astype(np.int32)], 255, cv2.LINE_AA, shift=4)
        mask = cv2.erode(mask, np.ones((2, 2), np.uint8)).astype(np.float32) / 255
        top, bottom = shape[upper_lip, 1].mean(), shape[lower_lip, 1].mean()
        split = top + 0.55 * (bottom - top)
        ys = np.arange(height, dtype=np.float32)[:, None]
        upper_alpha = mask * np.clip(split - ys, 0, 1)
        lower_alpha = mask * np.clip(ys - split, 0, 1)
        inside = mask > 0.5
        values = image[inside]
        brightness = values.mean(1)
        cavity = values[brightness <= np.quantile(brightness, 0.2)].mean(0) if len(values) else np.full(3, 40.0)
        sprites = np.stack([np.dstack([image, upper_alpha]), np.dstack([image, lower_alpha])]).astype(np.float32)
        anchor_vertices = (
            inner[0],
            inner[6],
            groups["nose_base"][2],
            groups["face_edge"][len(groups["face_edge"]) // 2],
        )
        teeth = cls(sprites, np.zeros((2, 2)), anchor_vertices, cavity.astype(np.float32), inner)
        teeth.anchors = teeth.anchor_points(shape)
        return teeth

    def opacity(self, shape: np.ndarray) -> float:
        """How much of the teeth shows for a model-frame shape (V, 2): 0 to 1 with the inner
        lips' mean vertical gap (``FADE_START``, ``FADE_WIDTH``)."""
        upper, lower = self._lip_pairs
        gap = float((shape[lower, 1] - shape[upper, 1]).mean())
        face_height = float(self.anchors[1, 1] - self.anchors[0, 1])
        # Python's min and max on floats: this runs for every rendered frame, and NumPy's clip on
        # a scalar costs more than the rest of the function.
        return min(max((gap / face_height - FADE_START) / FADE_WIDTH, 0.0), 1.0)

    @cached_property
    def _lip_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """The inner lips' facing points (upper, lower) as index arrays, computed once."""
        upper, lower = inner_lip_pairs(self.lips_inner)
        return np.asarray(upper), np.asarray(lower)

    def anchor_points(self, shape: np.ndarray) -> np.ndarray:
        """The upper and lower rows' virtual vertices for a model-frame shape: ndarray of shape (2, 2)."""
        left, right, nose, chin = self.anchor_vertices
        x = 0.5 * (shape[left, 0] + shape[right, 0])
        return np.array([[x, shape[nose, 1]], [x, shape[chin, 1]]])

    def _layer(self, shape: np.ndarray, transform: np.ndarray, size: tuple[int, int], origin=(0.0, 0.0)):
        """Cavity and both rows composited for ``shape`` (model frame), seen through ``transform``
        (model frame -> output), over an output box of ``size`` whose top-left is ``origin``."""
        width, height = size
        linear = transform[:, :2]
        offset = transform[:, 2] - np.asarray(origin, float)
        layer = np.empty((height, width, 3), np.float32)
        layer[:] = self.cavity
        colours, alphas = self._split_sprites
        for colour, alpha, displacement in zip(colours, alphas, self.anchor_points(shape) - self.anchors, strict=True):
            # The sprite moved by its displacement in the model frame, then into the box.
            moved = np.column_stack([linear, offset + linear @ displacement])
            placed = cv2.warpAffine(colour, moved, (width, height), flags=cv2.INTER_LINEAR)
            weight = cv2.warpAffine(alpha, moved, (width, height), flags=cv2.INTER_LINEAR)
            layer = cv2.blendLinear(placed, layer, weight, 1 - weight)
        return layer

    @cached_property
    def _split_sprites(self) -> tuple[np.ndarray, np.ndarray]:
        """The sprites' colour (2, h, w, 3) and alpha (2, h, w) as contiguous arrays, made once:
        OpenCV takes them as they are, where views of the RGBA sprites cost a copy per frame."""
        return np.ascontiguousarray(self.sprites[..., :3]), np.ascontiguousarray(self.sprites[..., 3])

    def paint(self, canvas: np.ndarray, shape: np.ndarray, placement: np.ndarray) -> None:
        """Draw the mouth interior for ``shape`` (model frame) into ``canvas`` (float32, in place),
        inside the inner lips, over what the canvas shows there, by :meth:`opacity`."""
        opacity = self.opacity(shape)
        if opacity <= 0:
            return
        mouth = shape[self.lips_inner] @ placement[:, :2].T + placement[:, 2]
        # Scalars from Python's math, as in geometry.mesh_box: this runs for every open mouth.
        (low_x, low_y), (high_x, high_y) = mouth.min(0).tolist(), mouth.max(0).tolist()
        height, width = canvas.shape[:2]
        x0, y0 = max(math.floor(low_x) - 2, 0), max(math.floor(low_y) - 2, 0)
        x1, y1 = min(math.ceil(high_x) + 3, width), min(math.ceil(high_y) + 3, height)
        if x1 <= x0 or y1 <= y0:
            return
        layer = self._layer(shape, placement, (x1 - x0, y1 - y0), (x0, y0))
        mask = np.zeros((y1 - y0, x1 - x0), np.uint8)
        cv2.fillPoly(mask, [np.round((mouth - [x0, y0]) * 16).astype(np.int32)], 255, cv2.LINE_AA, shift=4)
        alpha = mask.astype(np.float32)
        alpha *= opacity / 255
        region = canvas[y0:y1, x0:x1]
        region[...] = cv2.blendLinear(layer, region, alpha, 1 - alpha)

    def fill_reference(self, model, shape: np.ndarray, appearance: np.ndarray) -> np.ndarray:
        """The appearance with its mouth-opening pixels as the model shows them: the teeth and
        the cavity over the face's texture, by :meth:`opacity`, as :meth:`paint` draws them.

        The face is rendered over the teeth in the model frame, with its mouth opening left
        transparent, and the mouth pixels are read back: where the lips are apart they show the
        teeth and the cavity, and where they are closed (the opening has no area) the lips.
        """
        opacity = self.opacity(shape)
        if opacity <= 0:
            return appearance
        reference = model.reference_
        opening = model.openings_.get("lips_inner")
        if opening is None or not len(opening):
            return appearance
        inside = np.isin(reference.pixel_triangle, opening)
        if not inside.any():
            return appearance
        positions = reference.source_positions(shape)[inside].astype(np.float32)
        layer = self._layer(shape, np.array([[1.0, 0, 0], [0, 1.0, 0]]), reference.size)
        reference.paint(layer, appearance, shape, skip=opening)
        values = cv2.remap(
            layer,
            positions[None, :, 0],
            positions[None, :, 1],
            cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_REPLICATE,
        )[0]
        out = np.array(appearance, np.float32, copy=True).reshape(-1, 3)
        out[inside] = opacity * values + (1 - opacity) * out[inside]
        return out
