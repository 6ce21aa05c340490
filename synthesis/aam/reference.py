"""The reference frame of an AAM: its mean shape laid out in pixels, and the pixels inside it.

Appearance vectors are the RGB values of these P pixels (paper eq. 2). Sampling an image onto the
reference frame uses fixed barycentric coordinates, so it costs one small remap per frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from synthesis.geometry import rasterise, warp_into


@dataclass
class ReferenceFrame:
    """Mean shape in pixel coordinates with the mesh rasterised once.

    Attributes
    ----------
    shape : ndarray of shape (n_vertices, 2)
    triangles : ndarray of shape (n_triangles, 3)
    size : (width, height)
    pixels : ndarray of shape (P, 2), int
        (x, y) of the pixels inside the mesh.
    pixel_triangle : ndarray of shape (P,), int
    barycentric : ndarray of shape (P, 3)
    """

    shape: np.ndarray
    triangles: np.ndarray
    size: tuple[int, int]
    pixels: np.ndarray
    pixel_triangle: np.ndarray
    barycentric: np.ndarray

    @classmethod
    def build(
        cls, shape: np.ndarray, triangles: np.ndarray, margin: int = 2, keep_position: bool = False
    ) -> ReferenceFrame:
        """Lay ``shape`` out with its top-left corner ``margin`` pixels from the frame's origin, or,
        with ``keep_position``, where it already is (its coordinates must then be >= 0)."""
        shape = np.asarray(shape, float)
        if keep_position:
            if shape.min() < 0:
                raise ValueError("a shape kept in position needs coordinates >= 0")
        else:
            shape = shape - shape.min(0) + margin
        width, height = (np.ceil(shape.max(0)) + margin + 1).astype(int)
        index = rasterise(shape, triangles, (int(width), int(height)))
        ys, xs = np.nonzero(index >= 0)
        pixel_triangle = index[ys, xs]
        corners = shape[triangles[pixel_triangle]]  # (P, 3, 2)
        # Solve p = sum_k beta_k v_k with sum beta = 1 for each pixel.
        t = np.concatenate([np.transpose(corners, (0, 2, 1)), np.ones((len(xs), 1, 3))], axis=1)
        rhs = np.stack([xs, ys, np.ones_like(xs)], axis=1).astype(float)[..., None]
        barycentric = np.linalg.solve(t, rhs)[..., 0]
        return cls(
            shape,
            np.asarray(triangles),
            (int(width), int(height)),
            np.stack([xs, ys], 1),
            pixel_triangle,
            barycentric,
        )

    @property
    def n_pixels(self) -> int:
        return len(self.pixels)

    def source_positions(self, shape: np.ndarray) -> np.ndarray:
        """Where each reference pixel falls on a shape: ndarray of shape (P, 2)."""
        return self._interpolation @ np.asarray(shape, float)

    @property
    def _interpolation(self):
        """The barycentric weights as a sparse (P, n_vertices) matrix: positions are one product
        with the shape (a tenth of the time of gathering each pixel's corners)."""
        if getattr(self, "_interpolation_cache", None) is None:
            from scipy.sparse import csr_matrix

            corners = self.triangles[self.pixel_triangle]
            rows = np.repeat(np.arange(self.n_pixels), 3)
            self._interpolation_cache = csr_matrix(
                (self.barycentric.ravel(), (rows, corners.ravel())), shape=(self.n_pixels, len(self.shape))
            )
        return self._interpolation_cache

    def sample(self, image: np.ndarray, shape: np.ndarray) -> np.ndarray:
        """The image's appearance warped onto the reference frame.

        Parameters
        ----------
        image : ndarray of shape (H, W, 3)
        shape : ndarray of shape (n_vertices, 2)
            The mesh's position in ``image``.

        Returns
        -------
        ndarray of shape (P, 3), float32
        """
        positions = self.source_positions(shape).astype(np.float32)
        sampled = cv2.remap(
            np.asarray(image, np.float32),
            positions[None, :, 0],
            positions[None, :, 1],
            cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_REPLICATE,
        )
        return sampled[0]

    def to_image(self, appearance: np.ndarray) -> np.ndarray:
        """An appearance vector scattered into a (height, width, 3) float32 image of the frame.

        A two-pixel ring outside the mesh repeats the nearest inside pixel, so that bilinear
        sampling at the outline never blends in the empty background.
        """
        width, height = self.size
        image = np.zeros((height, width, 3), np.float32)
        values = np.asarray(appearance, np.float32).reshape(-1, 3)
        image[self.pixels[:, 1], self.pixels[:, 0]] = values
        ring, nearest = self._ring
        image[ring[:, 1], ring[:, 0]] = values[nearest]
        return image

    @property
    def _ring(self):
        if getattr(self, "_ring_cache", None) is None:
            width, height = self.size
            mask = np.zeros((height, width), np.uint8)
            mask[self.pixels[:, 1], self.pixels[:, 0]] = 1
            grown = cv2.dilate(mask, np.ones((5, 5), np.uint8)).astype(bool) & ~mask.astype(bool)
            # Labels of the nearest zero pixel of (1 - mask), i.e. of the nearest inside pixel,
            # numbered 1.. in raster order, which is the order of self.pixels.
            _, labels = cv2.distanceTransformWithLabels(1 - mask, cv2.DIST_L2, 3, labelType=cv2.DIST_LABEL_PIXEL)
            ys, xs = np.nonzero(grown)
            self._ring_cache = (np.stack([xs, ys], 1), labels[ys, xs] - 1)
        return self._ring_cache

    def paint(self, canvas: np.ndarray, appearance: np.ndarray, shape: np.ndarray, skip=None) -> np.ndarray:
        """Warp an appearance from the reference frame onto ``shape`` in ``canvas`` (float32, in place)."""
        return warp_into(
            canvas, self.to_image(appearance), self.shape, np.asarray(shape, float), self.triangles, skip=skip
        )
