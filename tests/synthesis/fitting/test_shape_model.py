"""The fitter's shape basis: orthonormal, similarity first, and projection with known answers."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose

from synthesis.fitting.shape_model import ShapeBasis, shape_size


def _square_mesh():
    mean = np.array([[0.0, 0.0], [100, 0], [100, 100], [0, 100], [50, 50]]) + 20
    # One deformation: the centre point moves right (not a similarity of the mean).
    mode = np.zeros((5, 2))
    mode[4, 0] = 1.0
    return mean, mode.ravel()[None, :]


def test_basis_is_orthonormal_and_starts_with_the_similarity_span():
    mean, modes = _square_mesh()
    basis = ShapeBasis.build(mean, modes)
    assert_allclose(basis.basis @ basis.basis.T, np.eye(5), atol=1e-12)
    # A pure similarity of the mean lies entirely in the first four rows.
    angle, scale = 0.1, 1.05
    rotation = scale * np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    moved = (mean - mean.mean(0)) @ rotation.T + mean.mean(0) + (3, -2)
    delta = (moved - mean).ravel()
    assert_allclose(np.linalg.norm(basis.deformation @ delta), 0, atol=1e-2)  # first order: small
    assert np.linalg.norm(basis.basis[:4] @ delta) > 0.99 * np.linalg.norm(delta)


def test_projection_of_a_moved_mean_shape_is_exact():
    mean, modes = _square_mesh()
    basis = ShapeBasis.build(mean, modes)
    angle = 0.3
    rotation = 2.0 * np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    image_shape = mean @ rotation.T + (100, 50)
    projected, linear = basis.project(image_shape, limit=None)
    assert_allclose(projected, image_shape, atol=1e-9)
    # The returned linear part maps the reference frame to the image: here rotation * scale.
    assert_allclose(linear, rotation, atol=1e-9)


def test_projection_keeps_a_planted_deformation_to_second_order():
    # Aligning by least squares shrinks a deformed shape by |d|^2 / |s0|^2: the error of keeping
    # a deformation t * d falls a hundredfold when t falls tenfold.
    mean, modes = _square_mesh()
    basis = ShapeBasis.build(mean, modes)
    direction = basis.deformation[0].reshape(-1, 2)
    rotation = 2.0 * np.array([[np.cos(0.3), -np.sin(0.3)], [np.sin(0.3), np.cos(0.3)]])
    errors = []
    for t in (1.0, 0.1):
        image_shape = (mean + t * direction) @ rotation.T + (100, 50)
        projected, _ = basis.project(image_shape, limit=None)
        errors.append(np.abs(projected - image_shape).max())
    assert errors[0] < 0.1  # image pixels, for a deformation of one unit on a shape of radius 140
    assert_allclose(errors[0] / errors[1], 100, rtol=0.05)


def test_projection_clips_coordinates_to_the_training_spread():
    mean, modes = _square_mesh()
    direction = ShapeBasis.build(mean, modes).deformation[0].reshape(-1, 2)
    training = np.stack([mean + t * direction for t in (-1.0, 1.0)])  # sd 1 along the mode
    basis = ShapeBasis.build(mean, modes, training)
    assert_allclose(basis.sd, [1.0], rtol=0.01)  # alignment shrinks a deformed shape slightly
    far = mean + 10 * direction
    projected, _ = basis.project(far, limit=3.0)
    offset = (projected - mean).ravel()
    # Clipped at 3 sd along the mode (the similarity re-applied moves it by a little more).
    assert_allclose(offset @ direction.ravel(), 3 * basis.sd[0], rtol=0.05)
    unclipped, _ = basis.project(far, limit=None)
    assert (unclipped - mean).ravel() @ direction.ravel() > 9


def test_shape_size_is_the_rms_radius():
    square = np.array([[1.0, 1], [-1, 1], [-1, -1], [1, -1]]) + 7
    assert shape_size(square) == np.sqrt(2)
