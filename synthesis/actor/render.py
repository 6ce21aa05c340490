"""Render the default actor: warp the photograph onto the deformed, rotated mesh, with the mouth
interior (a dark cavity, upper teeth fixed to the skull, lower teeth moving with the jaw) drawn
first and shown only where the lips part."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from synthesis.actor.expression import ACTIONS, mixed_actions
from synthesis.actor.face3d import HeadModel
from synthesis.actor.folds import SmileFolds, compose
from synthesis.actor.identity import Identity, load_identity
from synthesis.actor.rig import FaceRig
from synthesis.actor.wrinkles import ExpressionLines
from synthesis.geometry import PiecewiseAffineWarp
from synthesis.geometry.warp import rasterise

CAVITY_RGB = np.array([58.0, 22.0, 26.0])
# Skin stretched over a feature (the chin of an open jaw, the cheeks of a wide smile) thins and
# catches more light; skin pushed together bunches and shades itself. Brightness follows each
# triangle's area against the rest face to this power (a 30% stretch brightens by about 4%).
STRETCH_SHADING = 0.15
STRETCH_LIMITS = (0.9, 1.08)
TONGUE_RGB = np.array([150.0, 72.0, 78.0])


@dataclass
class FrameControls:
    """One frame's controls.

    visemes : ndarray of shape (5,)   jaw, round, spread, closure, labiodental
    emotion : ndarray of shape (6,)   intensity per emotion, ``synthesis.EMOTIONS`` order
    blink : float                     eyelid closure in [0, 1]
    pose : ndarray of shape (5,)      yaw, pitch, roll (degrees), dx, dy (pixels)
    """

    visemes: np.ndarray
    emotion: np.ndarray
    blink: float
    pose: np.ndarray


class ActorRenderer:
    """Renders frames of the default actor and reports where its landmarks are.

    Parameters
    ----------
    size : int
        Frame side in pixels.
    identity : Identity, optional
    """

    def __init__(self, size: int = 256, identity: Identity | None = None):
        self.identity = identity or load_identity(size)
        self.size = self.identity.size
        self.rig = FaceRig(self.identity)
        self.head = HeadModel.from_identity(self.identity, self.rig.rest)
        self.warp = PiecewiseAffineWarp(self.identity.triangles, (self.size, self.size))
        self.texture = self.identity.texture.astype(np.float32)
        self._teeth_layers = self._teeth_sprites()
        self.texture = self._texture_without_teeth()
        self.folds = SmileFolds(self.identity, self.texture, self.rig.unit)
        self.lines = ExpressionLines(self.identity, self.folds.folds, self.folds.rest, self.rig.unit)
        # Stretch is measured against the face with every control at zero (the rig's rest shape
        # after its constraints, which move the inner lip corners).
        relaxed, _ = self.rig.deform(np.zeros(5), np.zeros(len(ACTIONS)), 0.0)
        self._rest_areas = triangle_areas(relaxed, self.identity.triangles)
        # Eye and mouth openings are slivers at rest and not skin: they keep their brightness.
        self._skin = np.ones(len(self.identity.triangles), bool)
        for inside in self.identity.openings.values():
            self._skin[inside] = False
        self._rest_orientation = triangle_orientation(self.identity.vertices, self.identity.triangles)
        photo_anchor_depth = self.head.depth_at(self.rig.teeth_rest)
        self._teeth_depth = photo_anchor_depth

    def _texture_without_teeth(self) -> np.ndarray:
        """The photograph with its open mouth filled in from the lips around it.

        Lip triangles near the corners sample just inside the annotated inner contour; without
        this they would show slivers of the photograph's teeth when the mouth closes.
        """
        ident = self.identity
        inner = ident.points[ident.group("lips_inner")]
        mask = np.zeros((self.size, self.size), np.uint8)
        cv2.fillPoly(mask, [np.round(inner * 16).astype(np.int32)], 255, cv2.LINE_8, shift=4)
        mask = cv2.dilate(mask, np.ones((3, 3), np.uint8))
        # The smile's deep commissures, dark beyond the inner corners, would show as dots at the
        # corners of the relaxed (not smiling) rest mouth.
        outer = ident.points[ident.group("lips_outer")]
        thickness = max(int(round(2 * self.rig.unit)), 1)
        for inner_corner, outer_corner in ((inner[0], outer[0]), (inner[6], outer[8])):
            ends = [tuple(int(v) for v in np.round(p * 16)) for p in (inner_corner, outer_corner)]
            cv2.line(mask, ends[0], ends[1], 255, thickness, cv2.LINE_8, 4)
        filled = cv2.inpaint(ident.texture, mask, 3, cv2.INPAINT_TELEA)
        return filled.astype(np.float32)

    def _teeth_sprites(self) -> list[np.ndarray]:
        """Upper and lower teeth as RGBA layers over the full frame, at their photograph positions.

        The photograph smiles with its upper teeth showing: they are cut out from inside the inner
        lip contour. Its lower teeth are hidden, so the lower row is the upper one mirrored and
        shaded, as the paper's static teeth also use one fixed texture per row.
        """
        size, ident = self.size, self.identity
        inner = ident.points[ident.group("lips_inner")]
        mask = np.zeros((size, size), np.uint8)
        cv2.fillPoly(mask, [np.round(inner * 16).astype(np.int32)], 255, cv2.LINE_AA, shift=4)
        mask = cv2.erode(mask, np.ones((2, 2), np.uint8))
        top = float(self.rig.teeth_rest[0, 1])
        bottom = float(ident.points[self.rig.lower_inner, 1].mean())
        split = top + 0.7 * (bottom - top)
        ys = np.arange(size)[:, None]
        alpha = (mask / 255.0) * np.clip(split - ys + 0.5, 0, 1)
        # Extend the teeth upwards under the upper lip, so a raised lip shows no gap above them.
        height = int(np.ceil(self.rig.unit * 4))
        rgb = self.texture.copy()
        first_row = int(np.floor(top))
        for offset in range(1, height + 1):
            row = first_row - offset
            if row >= 0:
                rgb[row] = rgb[first_row + 1] * (1 - 0.05 * offset)
                alpha[row] = np.maximum(alpha[row], alpha[first_row + 2])
        alpha = cv2.GaussianBlur(alpha.astype(np.float32), (3, 3), 0.6)
        upper = np.dstack([rgb, alpha]).astype(np.float32)
        # The lower row: mirrored about its anchor, narrower and in shadow.
        ax, ay = self.rig.teeth_rest[0]
        bx, by = self.rig.teeth_rest[1]
        mirror = np.array([[0.9, 0, bx - 0.9 * ax], [0, -0.8, by + 0.8 * ay]], np.float32)
        lower = cv2.warpAffine(upper, mirror, (size, size), flags=cv2.INTER_LINEAR)
        lower[..., :3] *= np.array([0.8, 0.76, 0.7], np.float32)
        return [upper, lower]

    def controls_to_shape(self, controls: FrameControls):
        """Landmarks and mesh vertices for one frame's controls.

        Returns
        -------
        vertices : ndarray of shape (n_vertices, 2)
            In the frame, after head motion.
        teeth : ndarray of shape (2, 2)
            Upper and lower teeth anchors in the frame.
        face_frame : ndarray of shape (n_vertices, 2)
            Before head motion.
        """
        actions = mixed_actions(controls.emotion)
        face_frame, teeth = self.rig.deform(np.asarray(controls.visemes, float), actions, float(controls.blink))
        yaw, pitch, roll, dx, dy = controls.pose
        vertices = self.head.move(face_frame, self.identity.head_weight, (yaw, pitch, roll), (dx, dy))
        moved_teeth = self.head.move(teeth, np.ones(2), (yaw, pitch, roll), (dx, dy), depth=self._teeth_depth)
        return vertices, moved_teeth, face_frame

    def render(self, controls: FrameControls) -> tuple[np.ndarray, np.ndarray]:
        """Render one frame.

        Returns
        -------
        frame : ndarray of shape (size, size, 3), uint8 RGB
        landmarks : ndarray of shape (n_points, 2)
            The annotated points in this frame, in pixels.
        """
        vertices, teeth, face_frame = self.controls_to_shape(controls)
        angles = tuple(controls.pose[:3])
        actions = mixed_actions(controls.emotion)
        texture = compose(self.folds.rest, self.folds.weighted_layers(actions) + self.lines.weighted_layers(actions))
        map_x, map_y, index = self.warp.maps(self.identity.vertices, vertices, self._triangle_map(vertices))
        warped = cv2.remap(texture, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        pose_shading = cv2.remap(
            self.head.shading(angles), map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
        )
        light = pose_shading * self._stretch_shading(face_frame, index)
        face = cv2.multiply(warped, cv2.merge([light, light, light]))
        frame = self._composite_mouth(face, vertices, teeth, face_frame, angles[2])
        # Rounded and saturated to 8 bits (the values are never negative, so the absolute value
        # changes nothing).
        return cv2.convertScaleAbs(frame), vertices[: self.identity.n_points].copy()

    def _triangle_map(self, vertices: np.ndarray) -> np.ndarray:
        """The triangle under each frame pixel, with triangles turned inside out drawn first.

        A turned head folds a few thin triangles over at the face's edge (the jaw line against
        the neck); drawn in their usual order they would lay a dotted line of the photograph's
        background across the cheek. Drawn first, the triangles around them paint over them,
        as the lids and lips paint over a closed eye's or mouth's slivers.

        Returns
        -------
        ndarray of shape (size, size), int32
            Triangle indices in the identity's order, -1 off the mesh.
        """
        triangles = self.identity.triangles
        flipped = np.flatnonzero((triangle_orientation(vertices, triangles) != self._rest_orientation) & self._skin)
        if len(flipped) == 0:
            return self.warp.triangle_map(vertices)
        order = np.concatenate([flipped, np.setdiff1d(np.arange(len(triangles)), flipped)])
        index = rasterise(vertices, triangles[order], self.warp.size)
        return np.append(order, -1).astype(np.int32)[index]  # index -1 picks the appended -1

    def _stretch_shading(self, face_frame: np.ndarray, index: np.ndarray) -> np.ndarray:
        """Brightness factor per frame pixel from how stretched the skin under it is.

        Parameters
        ----------
        face_frame : ndarray of shape (n_vertices, 2)
            This frame's shape before head motion (turning the head stretches nothing).
        index : ndarray of shape (size, size), int32
            The triangle under each frame pixel, -1 off the mesh.

        Returns
        -------
        ndarray of shape (size, size), float32
        """
        ratio = triangle_areas(face_frame, self.identity.triangles) / self._rest_areas
        factor = np.clip(np.clip(ratio, 0.25, 4.0) ** STRETCH_SHADING, *STRETCH_LIMITS).astype(np.float32)
        factor[~self._skin] = 1.0
        per_pixel = np.append(factor, np.float32(1.0))[index]  # index -1 picks the appended 1
        # Smoothed over about three face units so triangle edges do not show as facets.
        return cv2.GaussianBlur(per_pixel, (0, 0), 3.0 * self.rig.unit)

    def _cavity(self, x0, y0, x1, y1, lower_anchor) -> np.ndarray:
        """The dark mouth cavity with a tongue that rests behind the lower teeth."""
        h, w = y1 - y0, x1 - x0
        cavity = np.broadcast_to(CAVITY_RGB, (h, w, 3)).copy()
        ys, xs = np.mgrid[y0:y1, x0:x1].astype(np.float32)
        cx, cy = lower_anchor
        u = self.rig.unit
        tongue = np.clip(1 - ((xs - cx) / (13 * u)) ** 2 - ((ys - cy + 3.5 * u) / (4.5 * u)) ** 2, 0, 1)
        cavity += (TONGUE_RGB - CAVITY_RGB) * np.sqrt(tongue)[..., None] * 0.8
        return cavity

    def _composite_mouth(self, face, vertices, teeth, face_frame, roll):
        inner = vertices[self.identity.group("lips_inner")]
        gap = self.rig.lip_gap(face_frame)
        if gap < 0.05:
            return face
        mask = np.zeros((self.size, self.size), np.uint8)
        cv2.fillPoly(mask, [np.round(inner * 16).astype(np.int32)], 255, cv2.LINE_AA, shift=4)
        x, y, w, h = cv2.boundingRect(np.round(inner).astype(np.int32))
        pad = 3
        x0, y0 = max(x - pad, 0), max(y - pad, 0)
        x1, y1 = min(x + w + pad, self.size), min(y + h + pad, self.size)
        if x1 <= x0 or y1 <= y0:
            return face
        region = (slice(y0, y1), slice(x0, x1))
        # Light reaches into the mouth only as it opens: a barely parted mouth is in shadow.
        light = float(np.clip(0.45 + gap / (10 * self.rig.unit), 0.45, 1.0))
        mouth = self._cavity(x0, y0, x1, y1, teeth[1])
        for layer, anchor_rest, anchor in zip(
            self._teeth_layers[::-1], self.rig.teeth_rest[::-1], teeth[::-1], strict=True
        ):
            rotation = cv2.getRotationMatrix2D((float(anchor_rest[0]), float(anchor_rest[1])), -float(roll), 1.0)
            rotation[:, 2] += anchor - anchor_rest
            rotation[:, 2] -= (x0, y0)
            placed = cv2.warpAffine(layer, rotation, (x1 - x0, y1 - y0), flags=cv2.INTER_LINEAR)
            a = placed[..., 3:4]
            mouth = mouth * (1 - a) + placed[..., :3] * light * a
        # A sliver of a gap would show the cavity as a dotted line: fade it in over the first 1.5 px.
        m = (mask[region] / 255.0)[..., None] * float(np.clip((gap - 0.3) / 1.5, 0, 1))
        face[region] = face[region] * (1 - m) + mouth * m
        return face


def _doubled_signed_areas(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])


def triangle_areas(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Unsigned area of each triangle: ndarray of shape (n_triangles,), at least 1e-6."""
    return np.maximum(0.5 * np.abs(_doubled_signed_areas(vertices, triangles)), 1e-6)


def triangle_orientation(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """+1 or -1 per triangle (which way round its corners go), 0 for a degenerate one."""
    return np.sign(_doubled_signed_areas(vertices, triangles))
