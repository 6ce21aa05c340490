"""Piecewise-affine warps between two configurations of one triangle mesh.

The destination image is rasterised once per configuration into a triangle-index map; each
destination pixel then takes its source position from its triangle's affine map. Neighbouring
triangles' maps agree on shared edges, so the source coordinates are continuous and the warped
image has no seams. One ``cv2.remap`` does the sampling.
"""

from __future__ import annotations

import math

import cv2
import numpy as np


def triangle_affines(src: np.ndarray, dst: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Affine maps taking each destination triangle onto its source triangle.

    Parameters
    ----------
    src : ndarray of shape (n_vertices, 2)
    dst : ndarray of shape (..., n_vertices, 2)
        One configuration, or a batch of them (the frames of a clip: one call for all).
    triangles : ndarray of shape (n_triangles, 3), int

    Returns
    -------
    ndarray of shape (..., n_triangles, 2, 3)
        ``A[t] @ [x, y, 1]`` is the source position of destination point (x, y) in triangle t.
        Degenerate destination triangles get the map of their first vertex (a constant).
    """
    # Closed form (a 2x2 inverse per triangle): a third of the time of a batched np.linalg.solve,
    # and this runs once per rendered frame.
    corners = np.asarray(triangles)
    dst = np.asarray(dst, float)
    d0, d1, d2 = (dst[..., corners[:, k], :] for k in range(3))
    s0, s1, s2 = (src[corners[:, k]] for k in range(3))
    e1, e2 = d1 - d0, d2 - d0
    f1, f2 = s1 - s0, s2 - s0
    det = e1[..., 0] * e2[..., 1] - e1[..., 1] * e2[..., 0]
    ok = np.abs(det) > 1e-9
    inverse_det = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)[..., None]
    # [e1 e2]^-1 = [[e2y, -e2x], [-e1y, e1x]] / det; the linear part is [f1 f2] [e1 e2]^-1.
    affines = np.empty((*d0.shape[:-1], 2, 3))
    affines[..., 0] = (f1 * e2[..., 1:] - f2 * e1[..., 1:]) * inverse_det
    affines[..., 1] = (f2 * e1[..., :1] - f1 * e2[..., :1]) * inverse_det
    affines[..., 2] = s0 - affines[..., 0] * d0[..., :1] - affines[..., 1] * d0[..., 1:]
    return affines


class PiecewiseAffineWarp:
    """Warp images from one mesh configuration to another.

    Parameters
    ----------
    triangles : ndarray of shape (n_triangles, 3), int
    size : (int, int)
        Destination (width, height) in pixels.
    """

    def __init__(self, triangles: np.ndarray, size: tuple[int, int]):
        self.triangles = np.asarray(triangles, np.int32)
        self.size = (int(size[0]), int(size[1]))
        width, height = self.size
        ys, xs = np.mgrid[0:height, 0:width].astype(np.float32)
        self._xs, self._ys = xs, ys

    def triangle_map(self, dst: np.ndarray) -> np.ndarray:
        """Rasterise the destination mesh: ndarray of shape (height, width), int32 triangle index or -1."""
        return rasterise(dst, self.triangles, self.size)

    def maps(self, src: np.ndarray, dst: np.ndarray, index: np.ndarray | None = None):
        """Source coordinates for every destination pixel.

        Returns
        -------
        map_x, map_y : ndarray of shape (height, width), float32
            -1 outside the mesh.
        index : ndarray of shape (height, width), int32
        """
        if index is None:
            index = self.triangle_map(dst)
        affines = triangle_affines(np.asarray(src, float), np.asarray(dst, float), self.triangles).astype(np.float32)
        # Pixels outside the mesh (index -1, which ``mode="wrap"`` sends to the last row) use an
        # all-zero affine and are then marked -1. One gather per coefficient from a small table
        # takes half the time of gathering (H, W, 2, 3) affines at once.
        table = np.concatenate([affines.reshape(-1, 6), np.zeros((1, 6), np.float32)])
        a = [np.take(table[:, k], index, mode="wrap") for k in range(6)]
        map_x = a[0] * self._xs
        map_x += a[1] * self._ys
        map_x += a[2]
        map_y = a[3] * self._xs
        map_y += a[4] * self._ys
        map_y += a[5]
        outside = index < 0
        map_x[outside] = -1
        map_y[outside] = -1
        return map_x, map_y, index

    def warp(self, image: np.ndarray, src: np.ndarray, dst: np.ndarray, border_value=0) -> np.ndarray:
        """The image defined on the ``src`` configuration, seen in the ``dst`` configuration."""
        map_x, map_y, _ = self.maps(src, dst)
        return cv2.remap(
            image, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=border_value
        )


def rasterise(points: np.ndarray, triangles: np.ndarray, size: tuple[int, int], origin=(0, 0)) -> np.ndarray:
    """Triangle index of every pixel of a box of ``size`` (width, height) whose top-left pixel
    is ``origin``.

    Returns
    -------
    ndarray of shape (height, width), int32
        -1 where no triangle covers the pixel; later triangles overwrite earlier ones.
    """
    return _rasterise_labels(points, triangles, size, origin).astype(np.int32) - 1


def _rasterise_labels(points, triangles, size, origin) -> np.ndarray:
    """As :func:`rasterise`, but triangle t is labelled t + 1 and uncovered pixels 0, in 8 bits
    when there are fewer than 255 triangles and 16 otherwise (less memory traffic than 32-bit
    labels, no -1 to fill first, and 8-bit labels can index tables with ``cv2.LUT``)."""
    if len(triangles) >= 65535:
        raise ValueError(f"{len(triangles)} triangles exceed 16-bit labels")
    width, height = size
    labels = np.zeros((height, width), np.uint8 if len(triangles) < 255 else np.uint16)
    pts = np.round((np.asarray(points, float) - np.asarray(origin, float)) * 16).astype(np.int32)
    # One gather for all triangles, and a list of their (3, 2) arrays: iterating a list and passing
    # OpenCV positional arguments (line type 8, 4 fractional bits) take a quarter less time per
    # call than iterating the array with keywords, and this runs once per triangle per frame.
    polygons = list(pts[np.asarray(triangles)])
    fill = cv2.fillConvexPoly
    for label, polygon in enumerate(polygons, start=1):
        fill(labels, polygon, label, cv2.LINE_8, 4)
    return labels


def _gather(tables: np.ndarray, labels: np.ndarray) -> list[np.ndarray]:
    """Each row of ``tables`` (k, n_labels) looked up at ``labels``: k arrays shaped like ``labels``.

    ``cv2.LUT`` for 8-bit labels (about twice as fast as ``np.take`` here), ``np.take`` otherwise.
    """
    if labels.dtype == np.uint8:
        padded = np.zeros((len(tables), 1, 256), np.float32)
        padded[:, 0, : tables.shape[1]] = tables
        return [cv2.LUT(labels, row) for row in padded]
    return [np.take(row, labels) for row in tables]


def mesh_box(points: np.ndarray, shape: tuple[int, int]) -> tuple[int, int, int, int] | None:
    """The pixel box (x0, y0, x1, y1), end-exclusive, that :func:`warp_into` paints for a mesh at
    ``points`` (n, 2) in an image of ``shape`` (height, width): its bounds with a pixel of margin
    each side, clipped to the image; None when nothing of it is inside."""
    height, width = shape
    # Scalars from Python's math: a fifth of the time of NumPy's floor, ceil and astype on two
    # values, and this runs for every rendered frame.
    (low_x, low_y), (high_x, high_y) = points.min(0).tolist(), points.max(0).tolist()
    x0, y0 = max(math.floor(low_x) - 1, 0), max(math.floor(low_y) - 1, 0)
    x1, y1 = min(math.ceil(high_x) + 2, width), min(math.ceil(high_y) + 2, height)
    if x1 <= x0 or y1 <= y0:
        return None
    return int(x0), int(y0), int(x1), int(y1)


def warp_into(
    canvas: np.ndarray,
    image: np.ndarray,
    src: np.ndarray,
    dst: np.ndarray,
    triangles: np.ndarray,
    skip: np.ndarray | None = None,
    feather: bool = True,
    affines: np.ndarray | None = None,
) -> np.ndarray:
    """Paint ``image`` (defined on the ``src`` mesh) onto ``canvas`` where the ``dst`` mesh lies.

    Only the bounding box of ``dst`` is computed, so the cost follows the face, not the frame.

    Parameters
    ----------
    canvas : ndarray of shape (H, W, C), float32; modified in place and returned
    image : ndarray of shape (h, w, C), float32
    src, dst : ndarray of shape (n_vertices, 2)
    triangles : ndarray of shape (n_triangles, 3)
    skip : ndarray of int, optional
        Triangles to leave transparent (a mouth opening with teeth behind it).
    feather : bool
        Soften the mesh's outline over about one pixel.
    affines : ndarray of shape (n_triangles, 2, 3), optional
        ``triangle_affines(src, dst, triangles)``, when the caller has them (computed for many
        frames in one call).
    """
    dst = np.asarray(dst, float)
    box = mesh_box(dst, canvas.shape[:2])
    if box is None:
        return canvas
    x0, y0, x1, y1 = box
    labels = _rasterise_labels(dst, triangles, (x1 - x0, y1 - y0), (x0, y0))
    # One table row per affine coefficient (relative to the box's origin) and one for coverage,
    # with a leading column of zeros for uncovered pixels (label 0); each is gathered by label, and
    # the coefficients are combined with broadcast pixel offsets.
    if affines is None:
        affines = triangle_affines(np.asarray(src, float), dst, triangles)
    # The maps from the box's pixels: A [x + x0, y + y0, 1] = A [x, y, 1] + A_linear [x0, y0].
    affines = affines.copy()
    affines[:, :, 2] += affines[:, :, 0] * x0 + affines[:, :, 1] * y0
    tables = np.zeros((7, len(triangles) + 1), np.float32)
    tables[:6, 1:] = affines.reshape(-1, 6).T
    tables[6, 1:] = 1
    if skip is not None and len(skip):
        tables[6, np.asarray(skip) + 1] = 0
    a00, a01, a02, a10, a11, a12, alpha = _gather(tables, labels)
    xs = np.arange(x1 - x0, dtype=np.float32)[None, :]
    ys = np.arange(y1 - y0, dtype=np.float32)[:, None]
    map_x = a00 * xs + a01 * ys + a02
    map_y = a10 * xs + a11 * ys + a12
    warped = cv2.remap(image, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    if feather:
        # Pixels on the inner side of the outline get partial coverage; nothing spills outside.
        alpha = cv2.blur(alpha, (3, 3)) * alpha
    if warped.ndim == 2:
        warped = warped[..., None]
    region = canvas[y0:y1, x0:x1]
    if region.ndim == 3 and region.shape[2] <= 4 and region.dtype == np.float32:
        # OpenCV's weighted blend: a tenth of the time of the same arithmetic in NumPy temporaries
        # (it divides by alpha + (1 - alpha) + 1e-5, a relative error of 1e-5).
        region[...] = cv2.blendLinear(warped.reshape(region.shape), region, alpha, 1 - alpha)
    else:
        region *= 1 - alpha[..., None]
        region += warped * alpha[..., None]
    return canvas
