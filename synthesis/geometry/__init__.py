"""Meshes and piecewise-affine warps shared by the actor and the AAMs."""

from synthesis.geometry.triangulation import constrained_delaunay, mesh_edges, triangles_inside
from synthesis.geometry.warp import PiecewiseAffineWarp, mesh_box, rasterise, triangle_affines, warp_into

__all__ = [
    "PiecewiseAffineWarp",
    "constrained_delaunay",
    "mesh_box",
    "mesh_edges",
    "rasterise",
    "triangle_affines",
    "triangles_inside",
    "warp_into",
]
