"""Expression lines drawn from the photograph's own crease.

Horizontal forehead lines come when the brows rise (across the forehead in afraid, in its middle
in sad, where only the inner brows rise), and vertical frown lines between the brows when they are
drawn down and together (angry). The photograph's forehead is smooth (it smiles with relaxed
brows), so unlike the smile folds there are no lines in it to give back. Its deepest crease is the
model instead: the upper nasolabial fold's dark detail (``SmileFolds.folds``), sampled across
the fold into a straight strip, each column shifted so the groove runs along the strip's middle,
is laid, thinner and tapered at its ends, along each line's path. Every line therefore carries
the photograph's crease profile, shadow colour and grain rather than a painted stroke, and lines
are kept to the skin (not under the fringe, not over the brows).

The lines are built once, in the rest texture; each frame adds them in proportion to its facial
actions, before the texture is warped, so they move and compress with the brows.
"""

from __future__ import annotations

import cv2
import numpy as np

from synthesis.actor.expression import ACTIONS, FACIAL_ACTIONS
from synthesis.actor.folds import LUMA, TextureLayer, nasolabial_paths
from synthesis.actor.identity import Identity
from synthesis.geometry import PiecewiseAffineWarp

STEP = 0.25  # pixels between the strip's samples
MAX_LINES = 1.6  # an intensity above 1 deepens the lines further, up to this factor
# Depth of each kind of line at full strength, in grey levels at the groove.
FOREHEAD_DEPTH = 28.0
GLABELLA_DEPTH = 34.0
# The actions that give a full line: the afraid face's brow raises, the angry face's frown.
FULL_INNER_RAISE = FACIAL_ACTIONS["afraid"]["brow_inner_raise"]
FULL_OUTER_RAISE = FACIAL_ACTIONS["afraid"]["brow_outer_raise"]
FULL_BROW_LOWER = FACIAL_ACTIONS["angry"]["brow_lower"]
FULL_BROW_TOGETHER = FACIAL_ACTIONS["angry"]["brow_together"]


class ExpressionLines:
    """Forehead and frown lines as layers over the rest texture.

    Parameters
    ----------
    identity : Identity
    folds : ndarray of shape (size, size, 3), float32
        The photograph's fold detail (``SmileFolds.folds``), the source of the crease.
    texture : ndarray of shape (size, size, 3), float32
        The rest texture, for telling skin from hair and brows.
    unit : float
        One face unit in pixels.

    Attributes
    ----------
    crease : ndarray of shape (n_across, n_along, 3), float32
        The straightened crease, scaled so its mean groove is 1 grey level deep.
    layers : dict of str to TextureLayer
        ``forehead_inner``, ``forehead_outer`` (the middle and the sides of the forehead lines)
        and ``glabella``.
    """

    def __init__(self, identity: Identity, folds: np.ndarray, texture: np.ndarray, unit: float):
        self.size = identity.size
        self.crease = crease_strip(folds, nasolabial_paths(identity, unit), unit)
        skin = skin_mask(identity, texture, unit)
        lines = forehead_paths(identity, unit)
        middle_x = identity.points[identity.group("nose_bridge"), 0].mean()
        span = abs(lines[0][-1, 0] - lines[0][0, 0])
        forehead = sum(self._lay(p, 1.6 * unit, depth=FOREHEAD_DEPTH, seed=k) for k, p in enumerate(lines))
        xs = np.arange(self.size, dtype=np.float32)
        # The inner brows lift the middle of the forehead, the outer brows its sides.
        middle = np.exp(-(((xs - middle_x) / (0.16 * span)) ** 2))[None, :, None]
        self.layers = {
            "forehead_inner": TextureLayer.bounded(forehead * middle * skin[..., None]),
            "forehead_outer": TextureLayer.bounded(forehead * (1 - middle) * skin[..., None]),
            "glabella": TextureLayer.bounded(
                sum(
                    self._lay(p, 1.3 * unit, depth=GLABELLA_DEPTH, seed=5 + k)
                    for k, p in enumerate(glabella_paths(identity, unit))
                )
                * skin[..., None]
            ),
        }

    def _lay(self, path: np.ndarray, half_width: float, depth: float, seed: int) -> np.ndarray:
        """The crease laid along ``path`` (ndarray of shape (k, 2)), ``2 * half_width`` pixels
        across, over the full texture; ``seed`` picks which stretch of the crease it takes, so
        neighbouring lines differ."""
        n_across, n_along = self.crease.shape[:2]
        start = (seed * 0.37 % 1.0) * 0.3 * n_along
        strip = np.roll(self.crease, -int(start), axis=1) * depth
        along = np.linspace(0, 1, n_along, dtype=np.float32)
        strip = strip * (np.clip(np.sin(np.pi * along), 0, 1) ** 0.6)[None, :, None]  # tapered ends
        points, normals = resample(path, 1.0)
        offsets = np.array([-half_width, 0.0, half_width])
        k = len(points)
        target = (points[:, None, :] + offsets[None, :, None] * normals[:, None, :]).reshape(-1, 2)
        source = np.stack(
            np.broadcast_arrays(
                np.linspace(0, n_along - 1, k)[:, None], ((offsets / half_width + 1) * (n_across - 1) / 2)[None, :]
            ),
            axis=-1,
        ).reshape(-1, 2)
        cells = np.arange(k - 1)[:, None] * 3 + np.arange(2)[None, :]
        corners = cells.reshape(-1)
        triangles = np.concatenate(
            [np.c_[corners, corners + 1, corners + 3], np.c_[corners + 1, corners + 4, corners + 3]]
        )
        map_x, map_y, _ = PiecewiseAffineWarp(triangles, (self.size, self.size)).maps(source, target)
        return cv2.remap(strip, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0)

    def weighted_layers(self, actions: np.ndarray) -> list[tuple[float, TextureLayer]]:
        """The layers one frame's facial actions (ndarray of shape (len(ACTIONS),)) deepen,
        each with its amount."""
        return [(amount, self.layers[name]) for name, amount in line_amounts(actions).items() if amount > 0]


def line_amounts(actions: np.ndarray) -> dict[str, float]:
    """How deep each layer is for one frame's facial actions: 0 for none, 1 at the afraid face's
    brow raises and the angry face's frown, up to ``MAX_LINES``."""

    def share(name: str, full: float) -> float:
        return max(float(actions[ACTIONS.index(name)]), 0.0) / full

    frown = 0.5 * share("brow_lower", FULL_BROW_LOWER) + 0.5 * share("brow_together", FULL_BROW_TOGETHER)
    return {
        "forehead_inner": min(share("brow_inner_raise", FULL_INNER_RAISE), MAX_LINES),
        "forehead_outer": min(share("brow_outer_raise", FULL_OUTER_RAISE), MAX_LINES),
        "glabella": min(frown, MAX_LINES),
    }


def resample(path: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points every ``step`` pixels along a polyline, and the unit normals there.

    Returns
    -------
    points, normals : ndarray of shape (k, 2)
    """
    path = np.asarray(path, float)
    lengths = np.r_[0.0, np.cumsum(np.hypot(*np.diff(path, axis=0).T))]
    t = np.linspace(0, lengths[-1], max(int(lengths[-1] / step) + 1, 2))
    points = np.c_[np.interp(t, lengths, path[:, 0]), np.interp(t, lengths, path[:, 1])]
    tangents = np.gradient(points, axis=0)
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    return points, np.c_[-tangents[:, 1], tangents[:, 0]]


def crease_strip(folds: np.ndarray, paths: list[np.ndarray], unit: float) -> np.ndarray:
    """The photograph's crease, straightened: samples across the upper part of each fold
    (nose wing to beside the mouth corner, where the fold is a clean groove), each column moved
    so its darkest point is the strip's middle row, the columns where the groove is shallower
    than half the deepest left out, and the whole scaled to a mean groove 1 grey level deep.

    Returns
    -------
    ndarray of shape (n_across, n_along, 3), float32
    """
    reach = 3.0 * unit
    offsets = np.arange(-2 * reach, 2 * reach + 1e-9, STEP)
    centre, half = len(offsets) // 2, int(round(reach / STEP))
    columns = []
    for path in paths:
        points, normals = resample(path[:2], STEP)
        map_x = (points[None, :, 0] + offsets[:, None] * normals[None, :, 0]).astype(np.float32)
        map_y = (points[None, :, 1] + offsets[:, None] * normals[None, :, 1]).astype(np.float32)
        strip = cv2.remap(folds, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        luma = cv2.GaussianBlur(strip @ LUMA, (0, 0), 1.0)
        depth, groove = luma.min(axis=0), luma.argmin(axis=0)
        deep = (depth <= 0.5 * depth.min()) & (np.abs(groove - centre) <= centre - half)
        for j in np.flatnonzero(deep):
            # Each side's columns count alike: the lit side's fold is darker, not better.
            columns.append(strip[groove[j] - half : groove[j] + half + 1, j] / -depth[j])
    if not columns:
        raise ValueError("the photograph's folds have no crease to sample")
    crease = np.stack(columns, axis=1).astype(np.float32)
    return crease / -float((crease.mean(axis=1) @ LUMA).min())


def skin_mask(identity: Identity, texture: np.ndarray, unit: float) -> np.ndarray:
    """Where the forehead is bare skin, in [0, 1]: near the colour of the skin between the
    brows, and clear of the brows themselves (the fringe and the brows are darker and more
    saturated, and a line over them would show as a scratch).

    Returns
    -------
    ndarray of shape (size, size), float32
    """
    points, group = identity.points, identity.group
    lab = cv2.cvtColor(np.clip(texture, 0, 255).astype(np.uint8), cv2.COLOR_RGB2LAB).astype(np.float32)
    bridge = points[group("nose_bridge")[0]]
    x, y = np.round(bridge).astype(int)
    r = max(int(round(3 * unit)), 1)
    reference = np.median(lab[y - r : y + r + 1, x - r : x + r + 1].reshape(-1, 3), axis=0)
    distance = np.linalg.norm(lab - reference, axis=-1)
    skin = np.clip((24.0 - distance) / 12.0, 0, 1)
    brows = np.zeros(skin.shape, np.uint8)
    for name in ("brow_left", "brow_right"):
        line = np.round(points[group(name)] * 16).astype(np.int32)
        cv2.polylines(brows, [line], False, 255, max(int(round(3 * unit)), 1), cv2.LINE_8, 4)
    clear = cv2.distanceTransform(255 - brows, cv2.DIST_L2, 5)
    skin *= np.clip((clear - 0.5 * unit) / unit, 0, 1)
    return cv2.GaussianBlur(skin, (0, 0), 0.7 * unit)


def forehead_paths(identity: Identity, unit: float) -> list[np.ndarray]:
    """Two forehead lines above the brows, following their arch at a quarter of its curvature.
    The inner and outer brow raises share them and differ in where along them they deepen.

    Returns
    -------
    list of ndarray of shape (k, 2)
        In rest pixels, lowest first.
    """
    points, group = identity.points, identity.group
    brows = np.concatenate([points[group("brow_left")], points[group("brow_right")]])
    brows = brows[np.argsort(brows[:, 0])]
    top = brows[:, 1].min()
    lines = []
    for k, (rise, inset) in enumerate(((2.6, 3.0), (5.4, 7.0))):
        xs = np.linspace(brows[0, 0] + inset * unit, brows[-1, 0] - inset * unit, 9)
        arch = np.interp(xs, brows[:, 0], brows[:, 1])
        wave = 0.3 * unit * np.sin(np.linspace(0, 3 * np.pi, len(xs)) + k)
        ys = top + 0.25 * (arch - top) - rise * unit + wave
        lines.append(np.c_[xs, ys])
    return lines


def glabella_paths(identity: Identity, unit: float) -> list[np.ndarray]:
    """Two frown lines between the inner brow ends, converging a little downwards.

    Returns
    -------
    list of ndarray of shape (2, 2)
        In rest pixels.
    """
    points, group = identity.points, identity.group
    left_end, right_end = points[group("brow_left")][-1], points[group("brow_right")][0]
    middle = 0.5 * (left_end + right_end)
    paths = []
    for side in (-1.0, 1.0):
        top = middle + [side * 2.6 * unit, -5.0 * unit]
        bottom = middle + [side * 1.8 * unit, 5.0 * unit]
        paths.append(np.array([top, bottom]))
    return paths
