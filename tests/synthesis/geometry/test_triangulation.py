import numpy as np
import pytest
from scipy.spatial import Delaunay

from synthesis.geometry import constrained_delaunay, mesh_edges, triangles_inside


def signed_areas(points, triangles):
    a, b, c = (points[triangles[:, i]] for i in range(3))
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def test_missing_constraint_is_recovered_by_a_flip():
    # A flat diamond: Delaunay joins the close pair (2, 3); the constraint asks for the long edge (0, 1).
    points = np.array([[0, 0], [10, 0], [5, 1], [5, -1]], float)
    plain = mesh_edges(Delaunay(points).simplices)
    assert (0, 1) not in plain and (2, 3) in plain
    triangles = constrained_delaunay(points, [(0, 1)])
    assert (0, 1) in mesh_edges(triangles)
    areas = signed_areas(points, triangles)
    assert np.all(areas > 0)
    assert areas.sum() == pytest.approx(10.0)  # the diamond's area is unchanged


def test_ring_of_a_thin_opening_becomes_mesh_edges(rng):
    # An eye-like ellipse, 10 points, with random points around it.
    t = np.linspace(0, 2 * np.pi, 10, endpoint=False)
    ring = np.column_stack([50 + 12 * np.cos(t), 50 + 2.5 * np.sin(t)])
    around = rng.uniform(0, 100, size=(60, 2))
    around = around[np.abs(around[:, 1] - 50) > 8]
    points = np.vstack([ring, around])
    constraints = [(i, (i + 1) % 10) for i in range(10)]
    triangles = constrained_delaunay(points, constraints)
    edges = mesh_edges(triangles)
    assert all((min(u, v), max(u, v)) in edges for u, v in constraints)
    assert np.all(signed_areas(points, triangles) > 0)
    inside = triangles_inside(points, triangles, list(range(10)))
    # 10 ring points fill the ellipse with exactly 8 triangles of total area pi * a * b (polygonal)
    assert len(inside) == 8
    x, y = ring.T
    polygon_area = 0.5 * abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1)))
    assert signed_areas(points, triangles[inside]).sum() == pytest.approx(polygon_area)


def test_default_identity_openings_are_unions_of_triangles():
    from synthesis.actor.identity import load_identity

    identity = load_identity(256)
    edges = mesh_edges(identity.triangles)
    for name, index in identity.openings.items():
        ring = identity.groups[name]
        assert all((min(a, b), max(a, b)) in edges for a, b in zip(ring, ring[1:] + ring[:1], strict=True))
        assert len(index) == len(ring) - 2, name
    # openings come first so that a closed opening is painted over by the skin around it
    first = np.concatenate(list(identity.openings.values()))
    assert sorted(first) == list(range(len(first)))
