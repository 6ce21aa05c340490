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
        width, height = size
        scale = width / self.plate.shape[1]
        plate, head, alpha = self.plate, self.head, self.alpha
        if (width, height) != (plate.shape[1], plate.shape[0]):
            plate = cv2.resize(plate, (width, height), interpolation=cv2.INTER_AREA)
            head = cv2.resize(head, (width, height), interpolation=cv2.INTER_AREA)
            alpha = cv2.resize(alpha, (width, height), interpolation=cv2.INTER_AREA)
        reference = self.reference * scale
        warp = relative_warp(reference if placement is None else placement, reference)
        head = cv2.warpAffine(head, warp, (width, height), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)
        alpha = cv2.warpAffine(alpha, warp, (width, height), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
        weight = alpha.astype(np.float32)[..., None] * np.float32(1 / 255)
        out = plate.astype(np.float32)
        out += weight * (head.astype(np.float32) - out)
        return out


def _grey_variance(images: np.ndarray) -> np.ndarray:
    """Per-pixel variance over frames of the grey level: ndarray (H, W) float32 (in chunks of
    rows, so that a float copy of every frame is never held at once)."""
    height = images.shape[1]
    out = np.empty(images.shape[1:3], np.float32)
    weights = np.array([0.299, 0.587, 0.114], np.float32)
    for top in range(0, height, 32):
        grey = images[:, top : top + 32].astype(np.float32) @ weights
        out[top : top + 32] = grey.var(axis=0)
    return out
