"""What the AAM renders around the face: a world-locked plate and a head-locked layer.

A frame is more than the face mesh: hair, ears, neck and shoulders surround it, and an AAM
without the domain extension does not model them. A single mean frame behind the face blurs them
(the head moves between frames) and leaves the face sliding over a still head: seams at the
hairline and a halo along the hair. So the backdrop is two layers learned from the training
frames:

- the **plate**, the per-pixel median of the frames as they are: what does not move with the head
  (the backdrop, the shoulders);
- the **head layer**, the per-pixel median of the frames aligned to the mean placement by their
  faces' similarity transforms: what moves with the head (hair, ears, neck), drawn at each frame's
  placement;

and an **alpha** saying, per pixel of the aligned frame, how much of it moves with the head: the
pixels whose variance falls most when the frames are aligned (the face itself is head-locked by
definition). The face (and, for ``full``, its extension) is warped on top as before.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from synthesis.image_quality import LUMA

# Smoothing of the variance maps before they are compared (pixels): single pixels' variances are
# noisy, and a head layer is a region, not a speckle.
VARIANCE_SMOOTHING = 3.0
# Variance (grey levels squared) added to both maps so that pixels still in every frame are not
# called head or world on the strength of noise.
VARIANCE_NOISE = 50.0
ALPHA_SMOOTHING = 1.5
# The layers' medians are taken over at most this many frames, spread evenly over the training
# set: a median of 421 full frames took 1.7 s, most of an AAM's build, for no visible difference.
MEDIAN_FRAMES = 48


def homogeneous(transform: np.ndarray) -> np.ndarray:
    """A (2, 3) affine transform as (3, 3)."""
    return np.vstack([transform, [0.0, 0.0, 1.0]])


def relative_warp(placement: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """The image-to-image affine (2, 3) taking a point drawn at ``reference`` placement to where
    ``placement`` draws it (both model frame -> image, (2, 3))."""
    return (homogeneous(placement) @ np.linalg.inv(homogeneous(reference)))[:2]


@dataclass
class BackdropLayers:
    """The plate, the head layer and its alpha, at the training frames' size.

    Attributes
    ----------
    plate : ndarray (H, W, 3) uint8
    head : ndarray (H, W, 3) uint8
        Drawn at ``reference`` placement.
    alpha : ndarray (H, W) uint8
        0 (world) to 255 (moves with the head), at ``reference`` placement.
    reference : ndarray (2, 3)
        The placement the head layer is drawn at (the model's mean placement).
    """

    plate: np.ndarray
    head: np.ndarray
    alpha: np.ndarray
    reference: np.ndarray

    @classmethod
    def fit(cls, images: np.ndarray, placements: np.ndarray, reference: np.ndarray, face: np.ndarray) -> BackdropLayers:
        """Learn the layers from training frames.

        Parameters
        ----------
        images : ndarray (n, H, W, 3) uint8
        placements : ndarray (n, 2, 3)
            Each frame's model frame -> image similarity (its face's).
        reference : ndarray (2, 3)
            The mean placement.
        face : ndarray (H, W) bool
            The face mesh drawn at ``reference`` (always head-locked).
        """
        n, height, width = images.shape[:3]
        aligned = np.empty(images.shape, np.uint8)
        for i in range(n):
            to_reference = relative_warp(reference, placements[i])
            aligned[i] = cv2.warpAffine(
                images[i], to_reference, (width, height), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT
            )
        some = np.unique(np.linspace(0, n - 1, min(n, MEDIAN_FRAMES)).round().astype(int))
        plate = np.median(images[some], axis=0).round().astype(np.uint8)
        head = np.median(aligned[some], axis=0).round().astype(np.uint8)
        world_variance = _grey_variance(images)
        head_variance = _grey_variance(aligned)
        world_variance = cv2.GaussianBlur(world_variance, (0, 0), VARIANCE_SMOOTHING)
        head_variance = cv2.GaussianBlur(head_variance, (0, 0), VARIANCE_SMOOTHING)
        # How much aligning the frames explains a pixel's variance, stretched so that a pixel whose
        # variance halves on alignment counts as wholly head-locked.
        alpha = np.clip(
            2.0 * (world_variance - head_variance) / (world_variance + head_variance + VARIANCE_NOISE), 0, 1
        )
        alpha[face] = 1.0
        alpha = cv2.GaussianBlur(alpha.astype(np.float32), (0, 0), ALPHA_SMOOTHING)
        return cls(plate, head, np.round(alpha * 255).astype(np.uint8), np.asarray(reference, float))

    def compose(self, placement: np.ndarray | None, size: tuple[int, int]) -> np.ndarray:
        """The backdrop of a frame whose face is drawn at ``placement`` (model frame -> image at
        ``size``; None: the reference placement), at ``size`` (width, height): ndarray (H, W, 3)
        float32."""
        return self.compose_frame(placement, size)[1]

    def compose_frame(self, placement: np.ndarray | None, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`compose` as uint8 (H, W, 3) and float32 (H, W, 3). Only the box that the head
        layer's alpha covers at this placement is warped and blended: a synthesized clip places
        every frame anew, and the whole frame's layers cost more than the face."""
        width, height = size
        plate_u8, plate, head, alpha, support = self._at_size(width, height)
        out, out_u8 = plate.copy(), plate_u8.copy()
        if support is None:
            return out_u8, out
        reference = self.reference * (width / self.plate.shape[1])
        warp = relative_warp(reference if placement is None else placement, reference)
        corners = np.array(
            [[support[0], support[1]], [support[2], support[1]], [support[0], support[3]], [support[2], support[3]]],
            float,
        )
        moved = corners @ warp[:, :2].T + warp[:, 2]
        x0, y0 = np.maximum(np.floor(moved.min(0)).astype(int) - 1, 0)
        x1, y1 = np.minimum(np.ceil(moved.max(0)).astype(int) + 2, [width, height])
        if x1 <= x0 or y1 <= y0:
            return out_u8, out
        local = warp.copy()
        local[:, 2] -= (x0, y0)
        box = (x1 - x0, y1 - y0)
        head_box = cv2.warpAffine(head, local, box, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)
        alpha_box = cv2.warpAffine(alpha, local, box, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
        weight = alpha_box[..., None] * np.float32(1 / 255)
        region = out[y0:y1, x0:x1]
        region += weight * (head_box - region)
        out_u8[y0:y1, x0:x1] = cv2.convertScaleAbs(region)
        return out_u8, out

    def _at_size(self, width: int, height: int):
        """The layers at an output size, cached: plate uint8 and float32, head float32, alpha
        float32, and the box (x0, y0, x1, y1) where the alpha is not zero (None if nowhere)."""
        cache = self.__dict__.setdefault("_sizes", {})
        if (width, height) not in cache:
            plate, head, alpha = self.plate, self.head, self.alpha
            if (width, height) != (plate.shape[1], plate.shape[0]):
                plate = cv2.resize(plate, (width, height), interpolation=cv2.INTER_AREA)
                head = cv2.resize(head, (width, height), interpolation=cv2.INTER_AREA)
                alpha = cv2.resize(alpha, (width, height), interpolation=cv2.INTER_AREA)
            ys, xs = np.nonzero(alpha)
            support = None if not len(xs) else (int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1)
            cache[(width, height)] = (
                plate,
                plate.astype(np.float32),
                head.astype(np.float32),
                alpha.astype(np.float32),
                support,
            )
        return cache[(width, height)]


def _grey_variance(images: np.ndarray) -> np.ndarray:
    """Per-pixel variance over frames of the grey level: ndarray (H, W) float32 (in chunks of
    rows, so that a float copy of every frame is never held at once)."""
    height = images.shape[1]
    out = np.empty(images.shape[1:3], np.float32)
    weights = LUMA.astype(np.float32)
    for top in range(0, height, 32):
        grey = images[:, top : top + 32].astype(np.float32) @ weights
        out[top : top + 32] = grey.var(axis=0)
    return out
