import numpy as np
import pytest
from skimage.metrics import structural_similarity

from synthesis.image_quality import luma, outline_band, psnr, ssim, ssim_map


@pytest.fixture
def pair(rng):
    clean = np.clip(np.cumsum(rng.normal(0, 8, (72, 90, 3)), axis=1) + 128, 0, 255).astype(np.uint8)
    noisy = np.clip(clean + rng.normal(0, 12, clean.shape), 0, 255).astype(np.uint8)
    return clean, noisy


def test_ssim_agrees_with_scikit_image(pair):
    clean, noisy = pair
    reference = structural_similarity(
        luma(clean), luma(noisy), gaussian_weights=True, sigma=1.5, use_sample_covariance=False, data_range=255
    )
    assert ssim(clean, noisy) == pytest.approx(reference, abs=1e-9)
    assert 0.2 < reference < 0.99


def test_ssim_of_known_cases(pair):
    clean, _ = pair
    assert ssim(clean, clean) == pytest.approx(1.0)
    # A flat image against a flat image of another level: luminance term only,
    # (2ab + C1) / (a^2 + b^2 + C1) with C1 = (0.01 * 255)^2.
    a, b = np.full((40, 40), 100.0), np.full((40, 40), 140.0)
    c1 = (0.01 * 255) ** 2
    assert ssim_map(a, b) == pytest.approx((2 * 100 * 140 + c1) / (100**2 + 140**2 + c1))


def test_ssim_over_a_box_reads_only_the_box(pair):
    clean, noisy = pair
    mixed = clean.copy()
    mixed[:, 45:] = noisy[:, 45:]
    assert ssim(clean, mixed, (0, 0, 35, 72)) == pytest.approx(1.0)
    assert ssim(clean, mixed, (55, 0, 90, 72)) < 0.99


def test_psnr_of_a_known_error():
    a = np.zeros((10, 10, 3), np.uint8)
    b = a + 5
    assert psnr(a, b) == pytest.approx(10 * np.log10(255**2 / 25))
    assert psnr(a, a) == float("inf")


def test_outline_band_is_the_ring_around_the_outline():
    mask = np.zeros((60, 60), bool)
    mask[20:40, 20:40] = True
    band = outline_band(mask, 4)
    assert band[30, 20] and band[30, 17] and band[30, 23]  # on, just outside, just inside the edge
    assert not band[30, 30] and not band[30, 10]  # deep inside and far outside
