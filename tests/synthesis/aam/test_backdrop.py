"""The backdrop's layers on a scene with a known answer: a textured disc (the head) that moves
over a textured, still world."""

import numpy as np
import pytest

from synthesis.aam.backdrop import BackdropLayers

SIZE = 96


@pytest.fixture(scope="module")
def scene():
    rng = np.random.default_rng(3)
    world = rng.integers(40, 200, (SIZE, SIZE, 3)).astype(np.uint8)
    pattern = rng.integers(0, 255, (SIZE, SIZE, 3)).astype(np.uint8)
    yy, xx = np.mgrid[:SIZE, :SIZE]
    reference = np.array([[1.0, 0.0, 48.0], [0.0, 1.0, 48.0]])  # model frame origin -> image centre
    images, placements = [], []
    for k in range(40):
        dx, dy = float(round(8 * np.sin(k * 0.7))), float(round(6 * np.cos(k * 1.3)))
        placement = reference + np.array([[0, 0, dx], [0, 0, dy]])
        image = world.copy()
        inside = (xx - 48 - dx) ** 2 + (yy - 48 - dy) ** 2 < 20**2
        # the head's texture moves with it (integer shifts keep it exact)
        shifted = np.roll(np.roll(pattern, int(round(dy)), 0), int(round(dx)), 1)
        image[inside] = shifted[inside]
        images.append(image)
        placements.append(placement)
    face = (xx - 48) ** 2 + (yy - 48) ** 2 < 8**2
    layers = BackdropLayers.fit(np.stack(images), np.stack(placements), reference, face)
    return world, pattern, reference, layers, (xx, yy)


def test_the_alpha_tells_the_head_from_the_world(scene):
    _, _, _, layers, (xx, yy) = scene
    radius = np.hypot(xx - 48, yy - 48)
    assert layers.alpha[radius < 14].mean() > 0.9 * 255
    assert layers.alpha[radius > 34].mean() < 0.05 * 255


def test_the_plate_is_the_world_where_the_head_never_goes(scene):
    world, _, _, layers, (xx, yy) = scene
    far = np.hypot(xx - 48, yy - 48) > 34
    assert np.abs(layers.plate[far].astype(int) - world[far]).max() == 0


def test_the_head_layer_follows_the_placement(scene):
    _, pattern, reference, layers, (xx, yy) = scene
    moved = reference + np.array([[0, 0, 5.0], [0, 0, -4.0]])
    composed = layers.compose(moved, (SIZE, SIZE))
    core = np.hypot(xx - 53, yy - 44) < 10
    expected = np.roll(np.roll(pattern, -4, 0), 5, 1)
    assert np.abs(composed[core] - expected[core]).mean() < 6
    # and at twice the size the same picture, scaled
    large = layers.compose(moved * 2, (2 * SIZE, 2 * SIZE))
    assert np.abs(large[::2, ::2][core] - composed[core]).mean() < 25
