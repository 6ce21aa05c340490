import cv2
import numpy as np
import pytest
from numpy.testing import assert_allclose

from synthesis.geometry import PiecewiseAffineWarp, triangle_affines, warp_into


def grid_mesh(size):
    xs = np.array([0, size / 3, 2 * size / 3, size - 1])
    points = np.array([[x, y] for y in xs for x in xs], float)
    triangles = []
    for r in range(3):
        for c in range(3):
            a, b, d, e = r * 4 + c, r * 4 + c + 1, (r + 1) * 4 + c, (r + 1) * 4 + c + 1
            triangles += [[a, b, e], [a, e, d]]
    return points, np.array(triangles)


def test_triangle_affines_recover_a_known_affine(rng):
    points, triangles = grid_mesh(64)
    true = np.array([[1.1, 0.2, 3.0], [-0.1, 0.9, -2.0]])
    src = points @ true[:, :2].T + true[:, 2]
    affines = triangle_affines(src, points, triangles)
    assert_allclose(affines, np.broadcast_to(true, affines.shape), atol=1e-9)


def test_identity_warp_returns_the_image(rng):
    points, triangles = grid_mesh(48)
    image = rng.integers(0, 255, size=(48, 48, 3)).astype(np.float32)
    warp = PiecewiseAffineWarp(triangles, (48, 48))
    out = warp.warp(image, points, points)
    assert_allclose(out[:47, :47], image[:47, :47], atol=1e-3)


def test_translated_mesh_translates_the_image(rng):
    points, triangles = grid_mesh(64)
    image = rng.integers(0, 255, size=(64, 64)).astype(np.float32)
    warp = PiecewiseAffineWarp(triangles, (64, 64))
    out = warp.warp(image, points, points + [5, 3])
    # The destination pixel (x, y) shows source (x - 5, y - 3) inside the moved mesh.
    assert_allclose(out[10:50, 10:50], image[7:47, 5:45], atol=1e-3)


def test_pixels_outside_the_mesh_are_marked():
    points, triangles = grid_mesh(32)
    warp = PiecewiseAffineWarp(triangles, (64, 64))
    map_x, _, index = warp.maps(points, points)
    assert (index[40:, 40:] == -1).all()
    assert (map_x[40:, 40:] == -1).all()
    assert (index[:30, :30] >= 0).all()


def test_triangle_affines_agree_with_a_solve_per_triangle(rng):
    # Independent computation: solve [x y 1] A^T = s for each random triangle on its own.
    src, dst = rng.random((30, 2)) * 100, rng.random((30, 2)) * 100
    triangles = np.array([rng.choice(30, 3, replace=False) for _ in range(50)])
    affines = triangle_affines(src, dst, triangles)
    for t, corners in enumerate(triangles):
        homogeneous = np.hstack([dst[corners], np.ones((3, 1))])
        assert_allclose(affines[t], np.linalg.solve(homogeneous, src[corners]).T, atol=1e-8)


def test_a_degenerate_triangle_maps_to_its_first_vertex():
    dst = np.array([[0.0, 0], [1, 1], [2, 2]])  # collinear
    src = np.array([[5.0, 6], [7, 8], [9, 1]])
    affines = triangle_affines(src, dst, np.array([[0, 1, 2]]))
    assert_allclose(affines[0], [[0, 0, 5], [0, 0, 6]])


def fine_grid_mesh(size, cells):
    """A (cells x cells) grid of squares, two triangles each: 2 * cells**2 triangles."""
    ticks = np.linspace(0, size - 1, cells + 1)
    points = np.array([[x, y] for y in ticks for x in ticks], float)
    n = cells + 1
    triangles = []
    for r in range(cells):
        for c in range(cells):
            a, b, d, e = r * n + c, r * n + c + 1, (r + 1) * n + c, (r + 1) * n + c + 1
            triangles += [[a, b, e], [a, e, d]]
    return points, np.array(triangles)


@pytest.mark.parametrize("cells", [4, 12])  # 32 triangles (8-bit labels) and 288 (16-bit labels)
def test_warp_into_agrees_with_the_full_frame_warp(rng, cells):
    # Independent path: PiecewiseAffineWarp rasterises the whole frame into int32 labels and
    # gathers with NumPy; warp_into works in the mesh's box with 8- or 16-bit labels.
    size = 64
    src, triangles = fine_grid_mesh(size, cells)
    dst = src * 0.6 + [12.3, 9.7] + rng.normal(0, 0.4, src.shape)
    image = rng.random((size, size, 3)).astype(np.float32) * 255
    full_frame = PiecewiseAffineWarp(triangles, (size, size))
    expected = full_frame.warp(image, src, dst)
    map_x, map_y, index = full_frame.maps(src, dst)
    canvas = warp_into(np.zeros((size, size, 3), np.float32), image, src, dst, triangles, feather=False)
    inside = index >= 0
    # Where the source position falls off the image the two border rules differ by design
    # (constant there, replicated here); compare everywhere else.
    sampled = inside & (map_x >= 0) & (map_y >= 0) & (map_x <= size - 1) & (map_y <= size - 1)
    assert sampled.sum() > 1000
    assert_allclose(canvas[sampled], expected[sampled], atol=1e-2)
    assert (canvas[~inside] == 0).all()


def test_warp_into_leaves_skipped_triangles_transparent(rng):
    src, triangles = grid_mesh(48)
    image = np.full((48, 48, 3), 200, np.float32)
    canvas = warp_into(np.full((48, 48, 3), 7, np.float32), image, src, src, triangles, skip=[8], feather=False)
    index = PiecewiseAffineWarp(triangles, (48, 48)).triangle_map(src)
    # The skipped triangle's interior keeps the canvas; the others show the image.
    interior = cv2.erode((index == 8).astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    assert interior.sum() > 20
    # (OpenCV's blend divides by alpha + (1 - alpha) + 1e-5: a relative error of 1e-5)
    assert_allclose(canvas[interior], 7, rtol=1e-4)
    assert np.isclose(canvas[(index >= 0) & (index != 8)], 200, rtol=1e-4).mean() > 0.95


def test_triangle_affines_of_a_batch_are_each_configuration_s(rng):
    src = rng.random((30, 2)) * 100
    triangles = np.array([rng.choice(30, 3, replace=False) for _ in range(50)])
    batch = rng.random((4, 3, 30, 2)) * 100  # any leading shape
    affines = triangle_affines(src, batch, triangles)
    assert affines.shape == (4, 3, 50, 2, 3)
    for index in np.ndindex(4, 3):
        assert_allclose(affines[index], triangle_affines(src, batch[index], triangles), rtol=0, atol=0)


def test_warp_into_with_given_affines_paints_what_it_computes_itself(rng):
    points, triangles = grid_mesh(48)
    image = rng.random((48, 48, 3)).astype(np.float32)
    dst = points * 0.8 + [6.3, 4.1]
    own = warp_into(np.zeros((48, 48, 3), np.float32), image, points, dst, triangles)
    given = warp_into(
        np.zeros((48, 48, 3), np.float32),
        image,
        points,
        dst,
        triangles,
        affines=triangle_affines(points, dst, triangles),
    )
    assert_allclose(given, own, rtol=0, atol=0)
    assert given.any()
