"""Triangulation of a landmark set in which given contour edges are guaranteed mesh edges.

The eye openings and the mouth opening must each be a union of triangles, so that they can
close to zero area and be masked exactly. A plain Delaunay triangulation does not promise that a
contour's edges appear; the missing ones are recovered here by edge flips (Lawson's method for
constrained triangulations), which suffices for the short, convex-ish contours of a face.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import Delaunay


def _orient(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    return float((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))


def _segments_cross(p, q, r, s) -> bool:
    """Proper crossing of segments pq and rs (shared end points do not count)."""
    return _orient(p, q, r) * _orient(p, q, s) < 0 and _orient(r, s, p) * _orient(r, s, q) < 0


def mesh_edges(triangles: np.ndarray) -> set[tuple[int, int]]:
    """The undirected edges of a triangle list, as sorted vertex pairs."""
    edges = set()
    for a, b, c in triangles:
        for u, v in ((a, b), (b, c), (c, a)):
            edges.add((min(u, v), max(u, v)))
    return edges


def constrained_delaunay(points: np.ndarray, constraints: list[tuple[int, int]], max_flips: int = 10000) -> np.ndarray:
    """Delaunay triangulation of ``points`` that contains every edge in ``constraints``.

    Parameters
    ----------
    points : ndarray of shape (n_points, 2)
    constraints : list of (int, int)
        Vertex index pairs that must be edges of the mesh.

    Returns
    -------
    ndarray of shape (n_triangles, 3), int
        Counter-clockwise triangles (in image coordinates with y down, as drawn on screen).

    Raises
    ------
    ValueError
        If a constraint cannot be recovered by flipping (crossing constraints, or collinear points).
    """
    points = np.asarray(points, float)
    triangles = [list(t) for t in Delaunay(points).simplices]
    for t in triangles:
        if _orient(*points[t]) < 0:
            t[1], t[2] = t[2], t[1]
    flips = 0
    for u, v in constraints:
        while (min(u, v), max(u, v)) not in mesh_edges(np.array(triangles)):
            crossing = _find_crossing_pair(points, triangles, u, v)
            if crossing is None or flips >= max_flips:
                raise ValueError(f"constraint edge ({u}, {v}) cannot be recovered by flips")
            i, j, a, b = crossing
            _flip(points, triangles, i, j, a, b)
            flips += 1
    return np.array(triangles, dtype=np.int32)


def _find_crossing_pair(points, triangles, u, v):
    """Two adjacent triangles whose shared edge crosses uv and whose quad is convex."""
    p, q = points[u], points[v]
    owner: dict[tuple[int, int], list[int]] = {}
    for index, t in enumerate(triangles):
        for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])):
            owner.setdefault((min(a, b), max(a, b)), []).append(index)
    for (a, b), owners in owner.items():
        if len(owners) != 2 or {a, b} & {u, v}:
            continue
        if not _segments_cross(p, q, points[a], points[b]):
            continue
        i, j = owners
        c = next(x for x in triangles[i] if x not in (a, b))
        d = next(x for x in triangles[j] if x not in (a, b))
        # The flip a-b -> c-d is valid only when c and d lie on opposite sides of ab and a, b on
        # opposite sides of cd (a convex quadrilateral).
        if _segments_cross(points[c], points[d], points[a], points[b]):
            return i, j, a, b
    return None


def _flip(points, triangles, i, j, a, b):
    """Replace the diagonal ab of the quad formed by triangles i and j with cd, keeping CCW order."""
    c = next(x for x in triangles[i] if x not in (a, b))
    d = next(x for x in triangles[j] if x not in (a, b))
    for index, tri in ((i, [c, a, d]), (j, [d, b, c])):
        if _orient(*points[tri]) < 0:
            tri[1], tri[2] = tri[2], tri[1]
        triangles[index] = tri


def triangles_inside(points: np.ndarray, triangles: np.ndarray, polygon: list[int]) -> np.ndarray:
    """Indices of the triangles all of whose vertices lie on the closed contour ``polygon`` and
    whose centroid lies inside it: the triangles that fill an opening.

    Returns
    -------
    ndarray of shape (n_inside,), int
    """
    import cv2

    contour = np.asarray(points, np.float32)[polygon].reshape(-1, 1, 2)
    on_contour = set(polygon)
    inside = []
    for index, tri in enumerate(triangles):
        if not set(tri.tolist()) <= on_contour:
            continue
        centroid = points[tri].mean(axis=0)
        if cv2.pointPolygonTest(contour, (float(centroid[0]), float(centroid[1])), False) > 0:
            inside.append(index)
    return np.array(inside, dtype=np.int32)
