"""The paper's equations on tiny constructed cases with known answers."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synthesis.aam.decomposition import combined_modes, greedy_region_modes, linear_blend, mode_weights
from synthesis.aam.extension import extend_modes
from synthesis.aam.laplacian import laplacian_operator, laplacian_vector
from synthesis.aam.pca import pca
from synthesis.aam.procrustes import apply, generalised_procrustes, invert, similarity

# A unit square split along a diagonal: vertices 0 (0,0), 1 (1,0), 2 (0,1), 3 (1,1).
SQUARE = np.array([[0, 0], [1, 0], [0, 1], [1, 1]], float)
SQUARE_TRIANGLES = np.array([[0, 1, 2], [1, 3, 2]])


def test_eq6_recovers_planted_pose_weights(rng):
    n_shape, n_app = 20, 60
    s_modes = np.linalg.qr(rng.standard_normal((n_shape, 2)))[0].T * [[3.0], [0.5]]
    a_modes = np.linalg.qr(rng.standard_normal((n_app, 2)))[0].T * [[10.0], [2.0]]
    planted = rng.standard_normal((5, 2))
    # components orthogonal to the modes must not disturb the weights
    s_noise = rng.standard_normal((5, n_shape))
    s_noise -= (s_noise @ s_modes.T / np.sum(s_modes**2, 1)) @ s_modes
    a_noise = rng.standard_normal((5, n_app))
    a_noise -= (a_noise @ a_modes.T / np.sum(a_modes**2, 1)) @ a_modes
    weights = mode_weights(planted @ s_modes + s_noise, planted @ a_modes + a_noise, s_modes, a_modes)
    assert_allclose(weights, planted, atol=1e-10)


def test_eq6_averages_disagreeing_shape_and_appearance_weights():
    s_mode, a_mode = np.array([[2.0, 0, 0]]), np.array([[0, 4.0]])
    weights = mode_weights(np.array([[6.0, 1, 1]]), np.array([[0, 4.0]]), s_mode, a_mode)
    # shape says 3, appearance says 1: eq. (6) takes their mean
    assert_allclose(weights, [[2.0]])


def test_eq8_matches_a_hand_computation():
    L = laplacian_operator(SQUARE, SQUARE_TRIANGLES).toarray()
    # edges 0-1, 0-2, 1-3, 2-3 have |d|^2 = 1; the diagonal 1-2 has |d|^2 = 2
    expected = np.array(
        [
            [2, -1, -1, 0],
            [-1, 2.5, -0.5, -1],
            [-1, -0.5, 2.5, -1],
            [0, -1, -1, 2],
        ]
    )
    assert_allclose(L, expected)
    p = np.array([[0.1, 0.2], [1.0, -0.3], [0.4, 1.5], [2.0, 2.0]])
    # delta_1 = (p1 - p0)/1 + (p1 - p2)/2 + (p1 - p3)/1, by eq. (8) directly
    delta_1 = (p[1] - p[0]) + (p[1] - p[2]) / 2 + (p[1] - p[3])
    assert_allclose(laplacian_vector(laplacian_operator(SQUARE, SQUARE_TRIANGLES), p.ravel())[2:4], delta_1)


def test_laplacian_coordinates_ignore_where_the_shape_is():
    """Eq. (7)'s point: moving the whole eye (a translation) changes no relative coordinate."""
    L = laplacian_operator(SQUARE, SQUARE_TRIANGLES)
    p = SQUARE + np.array([[0, 0], [0.2, 0], [0, -0.1], [0.1, 0.1]])
    assert_allclose(laplacian_vector(L, (p + [5, -3]).ravel()), laplacian_vector(L, p.ravel()), atol=1e-12)


def test_eq7_blink_weight_is_unaffected_by_a_shifted_eye():
    L = laplacian_operator(SQUARE, SQUARE_TRIANGLES)
    blink = np.array([[0, 0], [0, 0], [0, -1.0], [0, -1.0]]).ravel()  # the "upper lid" comes down
    no_appearance = np.zeros((1, 1)), np.ones((1, 1))
    closing = 0.7 * blink
    shifted = closing + np.tile([0.0, 0.4], 4)  # the eye also moved down (mouth opened, centroid fell)
    plain = mode_weights(shifted[None], no_appearance[0], blink[None], no_appearance[1])
    relative = mode_weights(shifted[None], no_appearance[0], blink[None], no_appearance[1], laplacian=L)
    # halved: eq. (7) averages with the (zero) appearance term
    assert relative[0, 0] == pytest.approx(0.5 * 0.7)
    assert plain[0, 0] != pytest.approx(0.5 * 0.7)


def test_eq10_reproduces_extended_shapes_exactly(rng):
    n_images, n_modes, n_new = 12, 5, 8
    coefficients = rng.standard_normal((n_images, n_modes))
    true_mean, true_modes = rng.standard_normal(n_new), rng.standard_normal((n_modes, n_new))
    extended = true_mean + coefficients @ true_modes
    mean, modes = extend_modes(extended, coefficients)
    assert_allclose(mean + coefficients @ modes, extended, atol=1e-10)
    assert_allclose(modes, true_modes, atol=1e-10)


def test_eq10_with_as_many_images_as_modes_is_exact_for_any_data(rng):
    coefficients = rng.standard_normal((6, 5))  # N = M + 1 with the mean term
    extended = rng.standard_normal((6, 10))
    mean, modes = extend_modes(extended, coefficients)
    assert_allclose(mean + coefficients @ modes, extended, atol=1e-9)


def test_similarity_and_procrustes_recover_known_transforms(rng):
    base = rng.standard_normal((12, 2))
    angle, scale, shift = 0.3, 1.7, np.array([4.0, -2.0])
    rot = scale * np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    moved = base @ rot.T + shift
    t = similarity(base, moved)
    assert_allclose(apply(t, base), moved, atol=1e-12)
    assert_allclose(apply(invert(t), moved), base, atol=1e-12)
    shapes = np.stack([base @ (s * np.eye(2)).T + o for s, o in [(1, 0), (2, 3), (0.5, -1)]])
    mean, transforms = generalised_procrustes(shapes)
    for shape, transform in zip(shapes, transforms, strict=True):
        assert_allclose(apply(transform, mean), shape, atol=1e-8)


def test_pca_matches_numpy_covariance_eigendecomposition(rng):
    data = rng.standard_normal((40, 6)) @ rng.standard_normal((6, 6))
    mean, components, variances = pca(data)
    eigenvalues, eigenvectors = np.linalg.eigh(np.cov(data.T))
    assert_allclose(variances, eigenvalues[::-1], rtol=1e-9)
    assert_allclose(np.abs(components @ eigenvectors[:, ::-1]), np.eye(6), atol=1e-8)
    assert_allclose(mean, data.mean(0))


def test_combined_modes_share_one_coefficient(rng):
    latent = rng.standard_normal((30, 1))
    shapes = latent @ np.array([[1.0, 2.0]])
    appearances = latent @ np.array([[10.0, 0.0, -5.0]])
    s_modes, a_modes, _ = combined_modes(shapes, appearances, shape_weight=3.0, n_modes=1)
    ratio_s = s_modes[0] / np.array([1.0, 2.0])
    ratio_a = a_modes[0] / np.array([10.0, 1e-300, -5.0])
    assert_allclose(ratio_s, ratio_s[0])
    assert ratio_a[0] == pytest.approx(ratio_a[2])
    assert ratio_s[0] == pytest.approx(ratio_a[0])


def test_greedy_regions_take_the_region_with_more_variance_first(rng):
    n = 50
    # region 0 (first three coordinates) varies five times as much as region 1 (last three)
    data = np.hstack([5 * rng.standard_normal((n, 3)), rng.standard_normal((n, 3))])
    data -= data.mean(0)
    weights = np.array([[1, 1, 1, 0, 0, 0], [0, 0, 0, 1, 1, 1]], float)
    shape_w = weights[:, :2]
    app_w = weights[:, 2:]
    _, _, owners = greedy_region_modes(data[:, :2], data[:, 2:], 1.0, shape_w, app_w, [2, 2])
    assert owners[:2] == [0, 0] and sorted(owners) == [0, 0, 1, 1]


def test_linear_blend_is_a_ramp_across_the_band():
    y = np.array([0.0, 9.0, 10.0, 11.0, 20.0])
    assert_allclose(linear_blend(y, boundary=10, half_width=1), [0, 0, 0.5, 1, 1])
