"""A depth profile for the photograph, so that head rotation changes the projected shape, and
Lambertian shading, so that appearance changes with pose as it does in real footage.

The head is an ellipsoid (face and hair) with a nose ridge, a nose tip, eye sockets, lips and
chin added as Gaussian bumps; depth is in the same pixel units as the image. A rotation turns
each vertex about a pivot in the neck and projects it orthographically.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from synthesis.actor.identity import Identity

LIGHT = np.array([-0.45, -0.5, 0.74])  # upper left, in front (x right, y down, z towards the camera)
LIGHT = LIGHT / np.linalg.norm(LIGHT)
AMBIENT = 0.45


def rotation_matrix(yaw: float, pitch: float, roll: float) -> np.ndarray:
    """Rotation for head angles in degrees: yaw about the vertical axis (positive turns the face to
    the image's right), pitch about the horizontal axis (positive nods down), roll in the image plane
    (positive tilts clockwise on screen).

    Returns
    -------
    ndarray of shape (3, 3)
    """
    y, p, r = np.radians([yaw, pitch, roll])
    ry = np.array([[np.cos(y), 0, np.sin(y)], [0, 1, 0], [-np.sin(y), 0, np.cos(y)]])
    # y points down: a positive pitch brings the top of the head towards the camera, chin away.
    rx = np.array([[1, 0, 0], [0, np.cos(p), np.sin(p)], [0, -np.sin(p), np.cos(p)]])
    rz = np.array([[np.cos(r), -np.sin(r), 0], [np.sin(r), np.cos(r), 0], [0, 0, 1]])
    return rz @ ry @ rx


@dataclass
class HeadModel:
    """Depth and normals of the identity's head, and the rigid motion of its vertices.

    Attributes
    ----------
    centre : ndarray of shape (2,)
        Ellipsoid centre in the image.
    pivot : ndarray of shape (3,)
        Rotation centre (x, y, z): in the neck, behind the face.
    vertex_depth : ndarray of shape (n_vertices,)
    normals : ndarray of shape (size, size, 3)
        Unit surface normals of every pixel at rest (0, 0, 1 off the head).
    head_mask : ndarray of shape (size, size)
        How much each pixel belongs to the head, in [0, 1].
    """

    centre: np.ndarray
    radii: np.ndarray
    pivot: np.ndarray
    vertex_depth: np.ndarray
    normals: np.ndarray
    head_mask: np.ndarray
    rest_shade: np.ndarray
    depth_fn: object = None
    _coarse_grid: tuple | None = field(default=None, repr=False, compare=False)

    def depth_at(self, xy: np.ndarray) -> np.ndarray:
        """Depth of image points at rest, ndarray of shape xy.shape[:-1]."""
        return self.depth_fn(np.asarray(xy, float))

    @classmethod
    def from_identity(cls, identity: Identity, rest_vertices: np.ndarray | None = None) -> HeadModel:
        """Build the head of ``identity``.

        ``rest_vertices`` (the rig's rest shape) give each vertex its depth; where two vertices
        meet at rest, such as the upper and lower lip of a closed mouth, they then share a depth and
        stay together as the head turns. The photograph's own positions are used otherwise.
        """
        pts = identity.points
        g = identity.group
        face_edge, hair = pts[g("face_edge")], pts[g("hair")]
        left, right = hair[:, 0].min(), hair[:, 0].max()
        top, chin = hair[:, 1].min(), face_edge[:, 1].max()
        centre = np.array([(left + right) / 2, (top + chin) / 2])
        radii = np.array([(right - left) / 2, (chin - top) / 2 * 1.02, (right - left) / 2 * 0.85])
        bumps = [
            (pts[g("nose_base")].mean(0) - [0, 0.01 * identity.size], 0.055, 0.028),
            (pts[g("nose_bridge")][1:].mean(0), 0.03, 0.02),
            (pts[g("eye_left")].mean(0), -0.018, 0.03),
            (pts[g("eye_right")].mean(0), -0.018, 0.03),
            (pts[g("lips_outer")].mean(0), 0.015, 0.045),
            (face_edge[len(face_edge) // 2] - [0, 0.02 * identity.size], 0.01, 0.03),
        ]
        size = identity.size
        bumps = [(np.asarray(c), a * size, s * size) for c, a, s in bumps]

        def depth(xy: np.ndarray) -> np.ndarray:
            u = (xy[..., 0] - centre[0]) / radii[0]
            v = (xy[..., 1] - centre[1]) / radii[1]
            inside = np.clip(1 - u**2 - v**2, 0, None)
            z = radii[2] * np.sqrt(inside)
            for c, amplitude, sigma in bumps:
                d2 = ((xy[..., 0] - c[0]) ** 2 + (xy[..., 1] - c[1]) ** 2) / (2 * sigma**2)
                z = z + amplitude * np.exp(-d2) * (inside > 0)
            return z

        ys, xs = np.mgrid[0:size, 0:size].astype(float)
        grid = np.stack([xs, ys], -1)
        z = depth(grid)
        dzdy, dzdx = np.gradient(z)
        normals = np.stack([-dzdx, -dzdy, np.ones_like(z)], -1)
        normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
        u = (xs - centre[0]) / radii[0]
        v = (ys - centre[1]) / radii[1]
        head_mask = np.clip((1 - u**2 - v**2) / 0.4, 0, 1) ** 2
        at_rest = identity.vertices if rest_vertices is None else rest_vertices
        vertex_depth = depth(at_rest) * identity.head_weight
        pivot = np.array([centre[0], chin + 0.03 * size, 0.0])
        rest_shade = AMBIENT + (1 - AMBIENT) * np.clip(normals @ LIGHT, 0, None)
        return cls(
            centre,
            radii,
            pivot,
            vertex_depth,
            normals.astype(np.float32),
            head_mask.astype(np.float32),
            rest_shade.astype(np.float32),
            depth,
        )

    def move(self, vertices: np.ndarray, weight: np.ndarray, angles, translation, depth=None) -> np.ndarray:
        """Rotate and translate the vertices rigidly, each by its head weight.

        Parameters
        ----------
        vertices : ndarray of shape (n_vertices, 2)
            Positions in the face's own frame (after expression and articulation).
        weight : ndarray of shape (n_vertices,)
            1 moves fully with the head, 0 stays put (background).
        angles : (yaw, pitch, roll) in degrees
        translation : (dx, dy) in pixels
        depth : ndarray of shape (n_vertices,), optional
            The points' depths; the mesh vertices' own by default.

        Returns
        -------
        ndarray of shape (n_vertices, 2)
        """
        rotation = rotation_matrix(*angles)
        depth = self.vertex_depth if depth is None else depth
        p = np.column_stack([vertices - self.pivot[:2], depth - self.pivot[2]])
        moved = (p @ rotation.T)[:, :2] + self.pivot[:2] + np.asarray(translation)
        return vertices + weight[:, None] * (moved - vertices)

    def shading(self, angles) -> np.ndarray:
        """Ratio of the rotated head's shading to the photograph's, per rest pixel.

        Returns
        -------
        ndarray of shape (size, size), float32
            1 off the head; the photograph already carries its own lighting, so only the change
            with pose is applied.
        """
        rotation = rotation_matrix(*angles).astype(np.float32)
        # (R n) . l == n . (R^T l): one matrix-vector product over all pixels.
        light = rotation.T @ LIGHT.astype(np.float32)
        # The ratio varies smoothly (the head's normals do), so it is computed on a grid of half
        # the resolution and interpolated; the head's outline keeps full resolution through
        # the mask, so off the head the ratio is exactly 1.
        normals, rest_shade = self._coarse()
        shade = AMBIENT + (1 - AMBIENT) * np.clip(normals @ light, 0, None)
        # Damped (power 0.7) and bounded: the photograph's own lighting is only approximately ours.
        coarse = np.clip(shade / rest_shade, 0.6, 1.35) ** 0.7 - 1
        size = self.head_mask.shape[::-1]
        return 1 + self.head_mask * cv2.resize(coarse, size, interpolation=cv2.INTER_LINEAR)

    def _coarse(self) -> tuple[np.ndarray, np.ndarray]:
        """Normals (unit length again) and their rest shading (at least 0.2) at half resolution;
        the rest shading comes from the same normals, so an unturned head's ratio is exactly 1."""
        if self._coarse_grid is None:
            height, width = self.head_mask.shape
            half = (max(width // 2, 1), max(height // 2, 1))
            normals = cv2.resize(self.normals, half, interpolation=cv2.INTER_AREA)
            normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
            rest_shade = np.maximum(AMBIENT + (1 - AMBIENT) * np.clip(normals @ LIGHT, 0, None), 0.2)
            self._coarse_grid = (normals.astype(np.float32), rest_shade.astype(np.float32))
        return self._coarse_grid
