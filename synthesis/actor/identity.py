"""The default identity: a public-domain photograph, its landmark annotation and its mesh.

Everything is expressed in the pixel coordinates of the output video (the photograph is cropped
to ``crop`` and scaled to ``size``), so the renderer, the landmarks and the ground truth agree.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import cv2
import numpy as np

from synthesis.geometry import constrained_delaunay, triangles_inside

FIXTURE_DIR = Path(__file__).resolve().parents[2] / "fixtures" / "identity"

# Vertices of the mesh that are not landmarks: they keep the forehead, cheeks and background
# triangles small, so that local deformations stay local. Photograph pixels.
HAIRLINE = [[184, 90], [200, 79], [225, 76], [250, 79], [268, 90]]
CHEEKS = [[196, 122], [254, 124], [206, 158], [246, 158]]
BODY = [[150, 170], [300, 170], [140, 240], [225, 215], [310, 240]]


@dataclass
class Identity:
    """A face photograph with its annotation, in output-video coordinates.

    Attributes
    ----------
    texture : ndarray of shape (size, size, 3), uint8 RGB
    points : ndarray of shape (n_points, 2)
        The annotated landmarks (face, then hair, ears, neck) at rest, in pixels.
    groups : dict of str to list of int
        Landmark indices per named contour or keypoint group.
    vertices : ndarray of shape (n_vertices, 2)
        Mesh vertices: the landmarks first, then auxiliary points and the frame border.
    triangles : ndarray of shape (n_triangles, 3), int
    """

    texture: np.ndarray
    points: np.ndarray
    groups: dict[str, list[int]]
    face_groups: list[str]
    extension_groups: list[str]
    vertices: np.ndarray
    triangles: np.ndarray
    n_aux_head: int
    size: int
    openings: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def n_points(self) -> int:
        return len(self.points)

    @cached_property
    def face_indices(self) -> np.ndarray:
        return np.array(sorted(i for g in self.face_groups for i in self.groups[g]))

    def group(self, name: str) -> np.ndarray:
        return np.asarray(self.groups[name])

    @cached_property
    def head_weight(self) -> np.ndarray:
        """How rigidly each mesh vertex follows the head, ndarray of shape (n_vertices,) in [0, 1]."""
        weight = np.zeros(len(self.vertices))
        weight[: self.n_points] = 1.0
        neck = self.group("neck")
        weight[neck] = [0.55, 0.2, 0.15, 0.2, 0.55]
        weight[self.n_points : self.n_points + self.n_aux_head] = 1.0
        return weight


def load_identity(size: int = 256, fixture: Path | None = None) -> Identity:
    """Load the default identity scaled to a ``size`` x ``size`` video.

    Parameters
    ----------
    size : int
        Output frame side in pixels (>= 64).
    fixture : Path, optional
        The annotation JSON; defaults to ``fixtures/identity/astronaut.json``.
    """
    if size < 64:
        raise ValueError(f"{size=} must be >= 64 pixels")
    fixture = fixture or FIXTURE_DIR / "astronaut.json"
    data = json.loads(fixture.read_text())
    image = cv2.cvtColor(cv2.imread(str(fixture.parent / data["image"])), cv2.COLOR_BGR2RGB)
    x0, y0, side = data["crop"]
    scale = size / side
    crop = image[y0 : y0 + side, x0 : x0 + side]
    texture = cv2.resize(crop, (size, size), interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_CUBIC)

    def to_frame(pts) -> np.ndarray:
        return (np.asarray(pts, float) - [x0, y0]) * scale

    points = to_frame(data["points"])
    aux_head = to_frame(HAIRLINE + CHEEKS)
    body = to_frame(BODY)
    edge = np.linspace(0, size - 1, 7)
    border = np.unique(
        np.concatenate(
            [
                np.stack([edge, np.zeros_like(edge)], 1),
                np.stack([edge, np.full_like(edge, size - 1)], 1),
                np.stack([np.zeros_like(edge), edge], 1),
                np.stack([np.full_like(edge, size - 1), edge], 1),
            ]
        ),
        axis=0,
    )
    vertices = np.vstack([points, aux_head, body, border])
    groups = {k: list(v) for k, v in data["groups"].items()}
    constraints = []
    for name in data["openings"] + ["lips_outer"]:
        ring = groups[name]
        constraints += [(ring[i], ring[(i + 1) % len(ring)]) for i in range(len(ring))]
    triangles = constrained_delaunay(vertices, constraints)
    inside = {name: triangles_inside(vertices, triangles, groups[name]) for name in data["openings"]}
    # Openings first: a warp rasterises triangles in order, and a closed eye or mouth is a sliver
    # whose outline must be painted over by the lids and lips around it.
    first = np.concatenate(list(inside.values()))
    order = np.concatenate([first, np.setdiff1d(np.arange(len(triangles)), first)])
    triangles = triangles[order]
    position = np.argsort(order)
    openings = {name: np.sort(position[index]) for name, index in inside.items()}
    return Identity(
        texture=texture,
        points=points,
        groups=groups,
        face_groups=data["face_groups"],
        extension_groups=data["extension_groups"],
        vertices=vertices,
        triangles=triangles,
        n_aux_head=len(aux_head),
        size=size,
        openings=openings,
    )
