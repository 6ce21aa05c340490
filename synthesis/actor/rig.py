"""The face rig: articulation, facial actions and blinks as displacements of the mesh vertices.

Controls (jaw, rounding, spreading, the facial actions of ``expression.ACTIONS``) each own a
displacement field over the vertices, and they combine as a real face's do, not linearly:

- the jaw rotates about its hinge, so the chin travels on an arc: its drop grows as the sine of
  the opening angle, and as the chin swings back the jaw line narrows and the chin rises again
  by the arc's versine (a second field, so an opening mouth is a curve in shape space);
- a smile flattens the rounding of /u w/ (the corners are pulled out as the lips push forward);
- lip closure rolls the lips in (their red margins thin as they press) and anger presses them
  harder on a closure;
- the face is slightly asymmetric: its left mouth corner and outer brow pull more than the right.

Lip closure, the labiodental lip tuck and blinks are constraints between paired contour points
(upper and lower lip, upper and lower lid) and are applied after the fields, which also keeps
the lips from crossing.

The rest shape has the mouth closed and does not smile: the photograph smiles with parted lips, so
its inner lip contours are brought together, the jaw closed by the same amount, and the mouth
corners brought down to the line where the lips meet.
"""

from __future__ import annotations

import numpy as np

from synthesis.actor.articulation import CONTROLS
from synthesis.actor.expression import ACTIONS, FACIAL_ACTIONS
from synthesis.actor.identity import Identity

JAW_RANGE = 14.0  # face units of chin travel at jaw = 1
REST_CORNER_DROP = 0.3  # face units the relaxed mouth's corners sit below the line where the lips meet
JAW_ANGLE = 0.45  # radians of jaw rotation at jaw = 1 (about 26 degrees, a wide-open vowel)
# Corner pull and outer brow raise are 1 + this on the face's left (x right of the mouth centre), 1 - this on its right
ASYMMETRY = 0.12
SMILE_CORNER_UP = FACIAL_ACTIONS["happy"]["corner_up"]  # the happy face's corner pull: a full smile
ANGRY_LIP_PRESS = FACIAL_ACTIONS["angry"]["lip_press"]  # anger's press: the firmest closure


def jaw_arc(jaw: float) -> tuple[float, float]:
    """The chin's drop (sine) and rise (versine) for a jaw opening, both 1 at jaw = 1.

    A closing jaw (negative opening, as an expression may ask) is linear: the hinge's arc only
    matters for opening.
    """
    if jaw <= 0:
        return float(jaw), 0.0
    angle = jaw * JAW_ANGLE
    return float(np.sin(angle) / np.sin(JAW_ANGLE)), float((1 - np.cos(angle)) / (1 - np.cos(JAW_ANGLE)))


class FaceRig:
    """Deform the identity's mesh from per-frame controls.

    Parameters
    ----------
    identity : Identity

    Attributes
    ----------
    unit : float
        One face unit in pixels (inter-ocular distance / 45).
    rest : ndarray of shape (n_vertices, 2)
        The neutral, mouth-closed shape.
    fields : ndarray of shape (n_linear, n_vertices, 2)
        Displacement per unit of each linear control: jaw, round, spread, then the facial actions.
    teeth_rest : ndarray of shape (2, 2)
        Upper and lower teeth anchors (the centre of each row's edge) at rest.
    """

    def __init__(self, identity: Identity):
        self.identity = identity
        g = identity.group
        self.lo, self.li = g("lips_outer"), g("lips_inner")
        self.eyes = [g("eye_left"), g("eye_right")]
        pts = identity.points
        iod = np.linalg.norm(pts[self.eyes[0]].mean(0) - pts[self.eyes[1]].mean(0))
        self.unit = iod / 45.0
        # Pairs of (upper, lower) points facing each other across the mouth and the eyes.
        self.lip_pairs = np.array([[self.li[k], self.li[12 - k]] for k in range(1, 6)])
        self.outer_pairs = np.array([[self.lo[k], self.lo[16 - k]] for k in range(1, 8)])
        self.lid_pairs = [np.array([[eye[k], eye[10 - k]] for k in range(1, 5)]) for eye in self.eyes]
        self.upper_inner = self.lip_pairs[:, 0]
        self.lower_inner = self.lip_pairs[:, 1]
        self.lower_outer = self.lo[9:16]
        self.upper_outer = self.lo[1:8]
        self.corners = np.array([self.lo[0], self.lo[8], self.li[0], self.li[6]])
        n_points = identity.n_points
        self.cheeks = np.arange(n_points + 5, n_points + 9)
        photo = identity.vertices
        self.teeth_rest = np.array([photo[self.upper_inner].mean(0), photo[self.lower_inner].mean(0)])
        self.rest, closed_by = self._closed_rest(photo)
        self.teeth_rest[1, 1] -= closed_by
        self.fields = np.stack([self._field(name) for name in self.linear_controls])
        self.jaw_arc = self._jaw_arc_field()

    def _jaw_arc_field(self) -> np.ndarray:
        """Displacement at the jaw's full versine (1 - cos of the opening angle, normalised to 1 at
        jaw = 1): the jaw line comes in as the chin swings back, the chin and lower lip rise."""
        u, rest = self.unit, self.rest
        weight = self._chin_weight()
        centre_x = rest[self.corners, 0].mean()
        field = np.zeros_like(rest)
        field[:, 0] = -(rest[:, 0] - centre_x) * 0.06 * weight
        field[:, 1] = -2.0 * u * weight
        field[self.lower_inner, 1] = -1.2 * u
        field[self.lower_outer, 1] = -1.6 * u
        return field

    linear_controls = ("jaw", "round", "spread", *tuple(a for a in ACTIONS if a != "jaw"))

    def _chin_weight(self) -> np.ndarray:
        """How much each vertex follows the chin: the lower face edge, lower cheeks and neck."""
        n = len(self.identity.vertices)
        weight = np.zeros(n)
        edge = self.identity.group("face_edge")
        weight[edge] = np.exp(-(((np.arange(len(edge)) - 8) / 3.4) ** 2))
        weight[self.cheeks[2:]] = 0.55
        neck = self.identity.group("neck")
        weight[neck] = [0.2, 0.05, 0.0, 0.05, 0.2]
        return weight

    def _closed_rest(self, photo: np.ndarray):
        rest = photo.copy()
        u = self.unit
        gaps = rest[self.lower_inner, 1] - rest[self.upper_inner, 1]
        rest[self.upper_inner, 1] += 0.4 * gaps
        rest[self.lower_inner, 1] -= 0.6 * gaps
        closed_by = 0.6 * float(gaps.mean())
        rest[self.lower_outer, 1] -= 0.9 * closed_by
        rest[:, 1] -= 0.8 * closed_by * self._chin_weight()
        # No smile at rest: the corners come in and down to just below the line where the lips
        # meet (a relaxed mouth's corners sit on it), the lips beside them and the lower cheeks
        # follow part of the way; each emotion's mouth is then its own (the texture's smile folds
        # are taken out by ``folds.SmileFolds``).
        centre_x = rest[self.corners, 0].mean()
        rest[self.corners, 0] -= np.sign(rest[self.corners, 0] - centre_x) * 1.5 * u
        meeting = 0.5 * (rest[self.li[3], 1] + rest[self.li[9], 1])
        drop = meeting + REST_CORNER_DROP * u - rest[self.corners, 1]
        rest[self.corners, 1] += drop
        rest[self.lo[[1, 7, 9, 15]], 1] += 0.5 * drop.mean()
        rest[self.cheeks[2:], 1] += 0.35 * drop.mean()
        return rest, closed_by

    def _field(self, name: str) -> np.ndarray:
        u, rest, g = self.unit, self.rest, self.identity.group
        field = np.zeros_like(rest)
        centre_x = rest[self.corners, 0].mean()
        side = np.sign(rest[:, 0] - centre_x)
        corners_outer = self.corners
        if name == "jaw":
            field[:, 1] += JAW_RANGE * u * self._chin_weight()
            field[self.lower_inner, 1] = JAW_RANGE * u
            field[self.lower_outer, 1] = 0.93 * JAW_RANGE * u
            field[self.upper_inner, 1] = -0.08 * JAW_RANGE * u
            field[corners_outer, 1] = 0.35 * JAW_RANGE * u
            field[corners_outer, 0] = -side[corners_outer] * 1.0 * u
        elif name == "round":
            field[corners_outer, 0] = -side[corners_outer] * 7.0 * u
            for ring in (self.li, self.lo):
                inner = np.setdiff1d(ring, corners_outer)
                field[inner, 0] = -(rest[inner, 0] - centre_x) * 0.35
            field[self.upper_outer, 1] = -1.5 * u
            field[self.lower_outer, 1] = 1.5 * u
        elif name == "spread":
            field[corners_outer, 0] = side[corners_outer] * 4.0 * u
            field[corners_outer, 1] = -1.2 * u
            for ring in (self.li, self.lo):
                inner = np.setdiff1d(ring, corners_outer)
                field[inner, 0] = (rest[inner, 0] - centre_x) * 0.1
        elif name in ("brow_inner_raise", "brow_outer_raise", "brow_lower", "brow_together"):
            for brow, inner_first in ((g("brow_left"), False), (g("brow_right"), True)):
                # 0 at the outer end of the brow, 1 at the inner end
                t = np.linspace(0, 1, len(brow))
                t = t[::-1] if inner_first else t
                if name == "brow_inner_raise":
                    field[brow, 1] = -u * t
                elif name == "brow_outer_raise":
                    field[brow, 1] = -u * (1 - t) * (1 + ASYMMETRY * side[brow])
                elif name == "brow_lower":
                    field[brow, 1] = u * (0.7 + 0.3 * t)
                else:
                    field[brow, 0] = -side[brow] * u * (0.3 + 0.7 * t)
            # the forehead (hairline) follows the brows a little
            hairline = np.arange(self.identity.n_points, self.identity.n_points + 5)
            if name in ("brow_inner_raise", "brow_outer_raise"):
                field[hairline, 1] = -0.25 * u
        elif name in ("upper_lid_raise", "lower_lid_raise"):
            for pairs in self.lid_pairs:
                column = 0 if name == "upper_lid_raise" else 1
                field[pairs[:, column], 1] = -u * np.array([0.6, 1.0, 1.0, 0.6])
        elif name == "corner_up":
            field[corners_outer, 1] = -u
            field[self.cheeks[2:], 1] = -0.4 * u
            field[self.lo[[1, 7, 9, 15]], 1] = -0.5 * u
            field *= (1 + ASYMMETRY * side)[:, None]
        elif name == "corner_out":
            field[corners_outer, 0] = side[corners_outer] * u
            field[self.lo[[1, 7, 9, 15]], 0] = side[self.lo[[1, 7, 9, 15]]] * 0.5 * u
            field[self.cheeks[2:], 0] = side[self.cheeks[2:]] * 0.3 * u
        elif name == "lip_press":
            field[self.upper_outer, 1] = u
            field[self.lower_outer, 1] = -u
            field[corners_outer, 0] = -side[corners_outer] * 0.4 * u
        elif name == "upper_lip_raise":
            field[self.upper_outer, 1] = -u
            field[self.upper_inner, 1] = -1.2 * u
        elif name == "lower_lip_push":
            field[self.lower_outer, 1] = -u
            field[self.lower_inner, 1] = -0.3 * u
        elif name == "nostril_flare":
            nose = g("nose_base")
            field[nose[[0, -1]], 0] = side[nose[[0, -1]]] * u
        elif name == "cheek_raise":
            field[self.cheeks[:2], 1] = -u
            field[self.cheeks[2:], 1] = -0.7 * u
            for pairs in self.lid_pairs:
                field[pairs[:, 1], 1] = -0.3 * u
        else:
            raise ValueError(f"unknown control {name!r}")
        return field

    def deform(self, visemes: np.ndarray, actions: np.ndarray, blink: float) -> tuple[np.ndarray, np.ndarray]:
        """Vertices in the face's own frame (before head motion) for one frame's controls.

        Parameters
        ----------
        visemes : ndarray of shape (5,)
            jaw, round, spread, closure, labiodental.
        actions : ndarray of shape (len(ACTIONS),)
            Facial action amplitudes (``expression.mixed_actions``).
        blink : float
            Eyelid closure, 0 open to 1 closed.

        Returns
        -------
        vertices : ndarray of shape (n_vertices, 2)
        teeth : ndarray of shape (2, 2)
            Upper and lower teeth anchors.
        """
        jaw = visemes[CONTROLS.index("jaw")] + actions[ACTIONS.index("jaw")]
        drop, rise = jaw_arc(jaw)
        smile = float(np.clip(actions[ACTIONS.index("corner_up")] / SMILE_CORNER_UP, 0, 1.5))
        rounding = visemes[1] * (1 - 0.4 * min(smile, 1.0))
        coefficients = np.concatenate(
            [[drop, rounding, visemes[2]], [actions[ACTIONS.index(a)] for a in self.linear_controls[3:]]]
        )
        v = self.rest + np.tensordot(coefficients, self.fields, axes=1) + rise * self.jaw_arc
        u = self.unit
        upper, lower = self.upper_inner, self.lower_inner
        closure, tuck = float(np.clip(visemes[3], 0, 1)), float(np.clip(visemes[4], 0, 1))
        if closure > 0:
            mid = 0.5 * (v[upper, 1] + v[lower, 1])
            v[upper, 1] += closure * (mid - v[upper, 1])
            v[lower, 1] += closure * (mid - v[lower, 1])
            # Pressed lips roll in: the red margins thin, more so in anger's press.
            press = 0.25 + 0.15 * float(np.clip(actions[ACTIONS.index("lip_press")] / ANGRY_LIP_PRESS, 0, 1.5))
            upper_outer, lower_outer = self.outer_pairs[:, 0], self.outer_pairs[:, 1]
            v[upper_outer, 1] += closure * press * (v[upper, 1].mean() - v[upper_outer, 1])
            v[lower_outer, 1] += closure * press * (v[lower, 1].mean() - v[lower_outer, 1])
        if tuck > 0:
            # The lower lip rises to the upper teeth's edge, about 3.5 units below the upper lip.
            target = self.rest[upper, 1] + 3.5 * u
            shift = tuck * (target - v[lower, 1])
            v[lower, 1] += shift
            v[self.lower_outer, 1] += 0.75 * shift.mean()
            v[upper, 1] -= 1.5 * u * tuck
        v[lower, 1] = np.maximum(v[lower, 1], v[upper, 1])
        # A mouth corner is where the lips meet: never above the upper lip beside it nor below the
        # lower one (a corner pulled down past a tucked lower lip would open a dark spike).
        for corner, above, below in ((self.li[0], self.li[1], self.li[11]), (self.li[6], self.li[5], self.li[7])):
            v[corner, 1] = np.clip(v[corner, 1], v[above, 1], v[below, 1])
        v[self.outer_pairs[:, 1], 1] = np.maximum(v[self.outer_pairs[:, 1], 1], v[self.outer_pairs[:, 0], 1] + 1.5 * u)
        if blink > 0:
            for pairs in self.lid_pairs:
                top, bottom = v[pairs[:, 0], 1].copy(), v[pairs[:, 1], 1].copy()
                gap = np.maximum(bottom - top, 0)
                v[pairs[:, 0], 1] = top + blink * 0.85 * gap
                v[pairs[:, 1], 1] = bottom - blink * 0.15 * gap
        teeth = self.teeth_rest.copy()
        teeth[1, 1] += JAW_RANGE * u * drop + rise * self.jaw_arc[self.lower_inner, 1].mean()
        return v, teeth

    def lip_gap(self, vertices: np.ndarray) -> float:
        """Mean vertical gap between the inner lips, in pixels."""
        return float(np.mean(vertices[self.lower_inner, 1] - vertices[self.upper_inner, 1]))

    def eye_aperture(self, vertices: np.ndarray) -> float:
        """Mean vertical opening of both eyes, in pixels."""
        gaps = [vertices[p[:, 1], 1] - vertices[p[:, 0], 1] for p in self.lid_pairs]
        return float(np.mean(np.concatenate(gaps)))
