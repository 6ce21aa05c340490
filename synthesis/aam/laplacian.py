"""Laplacian coordinates on the AAM mesh (paper eq. 8)."""

from __future__ import annotations

import numpy as np
from scipy import sparse

from synthesis.geometry import mesh_edges


def laplacian_operator(mean_shape: np.ndarray, triangles: np.ndarray) -> sparse.csr_matrix:
    """The operator L with (L p)_i = sum_{j in N(i)} (p_i - p_j) / |d_ij|^2   (eq. 8).

    N(i) is the one-neighbourhood of vertex i in the mesh and d_ij the distance between i and j in
    the mean shape, so the weights are fixed by the mean shape and L is linear in p.

    Parameters
    ----------
    mean_shape : ndarray of shape (n_vertices, 2)
    triangles : ndarray of shape (n_triangles, 3)

    Returns
    -------
    scipy.sparse.csr_matrix of shape (n_vertices, n_vertices)
        Apply it to the (n_vertices, 2) array of positions.
    """
    n = len(mean_shape)
    rows, cols, weights = [], [], []
    for i, j in mesh_edges(triangles):
        d2 = float(np.sum((mean_shape[i] - mean_shape[j]) ** 2))
        if d2 == 0:
            raise ValueError(f"vertices {i} and {j} coincide in the mean shape")
        w = 1.0 / d2
        rows += [i, j]
        cols += [j, i]
        weights += [w, w]
    adjacency = sparse.csr_matrix((weights, (rows, cols)), shape=(n, n))
    degree = sparse.diags(np.asarray(adjacency.sum(axis=1)).ravel())
    return (degree - adjacency).tocsr()


def laplacian_vector(operator: sparse.csr_matrix, shape_vector: np.ndarray) -> np.ndarray:
    """L applied to a flattened shape ``(x1, y1, x2, y2, ...)``; returns the flattened deltas.

    Works on one vector of shape (2V,) or a batch of shape (n, 2V).
    """
    vectors = np.atleast_2d(shape_vector)
    points = vectors.reshape(len(vectors), -1, 2)
    out = np.stack([operator @ p for p in points]).reshape(len(vectors), -1)
    return out[0] if np.ndim(shape_vector) == 1 else out
