"""Full-reference image quality: SSIM (Wang et al. 2004) and PSNR, over a region of a frame.

SSIM is computed on the luma (ITU-R BT.601) with an 11-tap Gaussian window of sigma 1.5 and the
constants K1 = 0.01, K2 = 0.03 of the paper, the reference parameters that scikit-image's
``structural_similarity(gaussian_weights=True, sigma=1.5, use_sample_covariance=False,
data_range=255)`` also implements (the test suite compares the two).
"""

from __future__ import annotations

import cv2
import numpy as np

LUMA = np.array([0.299, 0.587, 0.114])  # ITU-R BT.601: the one luma weighting of the project


def luma(image: np.ndarray) -> np.ndarray:
    """ndarray (H, W) float64 of an RGB image (H, W, 3) (a grey image is returned as float)."""
    image = np.asarray(image, float)
    return image @ LUMA if image.ndim == 3 else image


def ssim_map(a: np.ndarray, b: np.ndarray, data_range: float = 255.0) -> np.ndarray:
    """Local SSIM of two images of the same size: ndarray (H, W).

    Parameters
    ----------
    a, b : ndarray (H, W, 3) RGB or (H, W) grey
    """
    x, y = luma(a), luma(b)
    if x.shape != y.shape:
        raise ValueError(f"images of shapes {x.shape} and {y.shape}: SSIM needs the same size")
    c1, c2 = (0.01 * data_range) ** 2, (0.03 * data_range) ** 2

    def blur(image):
        return cv2.GaussianBlur(image, (11, 11), 1.5, borderType=cv2.BORDER_REFLECT)

    mx, my = blur(x), blur(y)
    vx = blur(x * x) - mx * mx
    vy = blur(y * y) - my * my
    cxy = blur(x * y) - mx * my
    return ((2 * mx * my + c1) * (2 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2))


def ssim(a: np.ndarray, b: np.ndarray, box: tuple[int, int, int, int] | None = None) -> float:
    """Mean SSIM over ``box`` (x0, y0, x1, y1), or over the whole image without one. Windows near
    the box's edge see the pixels beyond it, as the eye does."""
    local = ssim_map(a, b)
    if box is None:
        return float(local[5:-5, 5:-5].mean())  # skimage's crop of the window's half-width
    x0, y0, x1, y1 = box
    return float(local[y0:y1, x0:x1].mean())


def psnr(a: np.ndarray, b: np.ndarray, box: tuple[int, int, int, int] | None = None) -> float:
    """Peak signal-to-noise ratio in dB (peak 255) of RGB images over ``box`` (inf if equal)."""
    if box is not None:
        x0, y0, x1, y1 = box
        a, b = a[y0:y1, x0:x1], b[y0:y1, x0:x1]
    mse = np.mean((np.asarray(a, float) - np.asarray(b, float)) ** 2)
    return float("inf") if mse == 0 else float(10 * np.log10(255.0**2 / mse))


def outline_band(mask: np.ndarray, width: int = 4) -> np.ndarray:
    """The pixels within ``width`` of a region's outline, on both sides: ndarray (H, W) bool."""
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * width + 1, 2 * width + 1))
    region = mask.astype(np.uint8)
    return cv2.dilate(region, kernel).astype(bool) & ~cv2.erode(region, kernel).astype(bool)
