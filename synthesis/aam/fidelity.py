"""How faithfully an AAM renders a recorded frame back, judged on pixels.

Each frame is encoded from its image and landmarks and rendered at its own placement (the
similarity that takes the model frame onto the frame's landmarks), so the comparison sees the
model's representation and its rendering (warp, region blending, teeth, backdrop) together. SSIM
and PSNR are taken over the head's box; the mean error in a band around each region's outline is
set against the error inside the regions, so that a seam or halo shows as a band worse than the
interior even when the frame's average hides it.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from synthesis.aam.model import AAM
from synthesis.aam.procrustes import apply
from synthesis.geometry.warp import rasterise
from synthesis.image_quality import outline_band, psnr, ssim

BAND = 4  # pixels either side of an outline
OUTLINES = ("face", "mouth", "backdrop")


def reconstruct(aam: AAM, image: np.ndarray, landmarks: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A recorded frame encoded and rendered back at its own placement.

    Parameters
    ----------
    image : ndarray (H, W, 3) uint8
    landmarks : ndarray (n_points, 2)
        The corpus's points of the frame (or just the model's vertices).

    Returns
    -------
    rendered : ndarray (H, W, 3) uint8
    params : ndarray (n_modes,)
    placement : ndarray (2, 3)
        Model frame -> image.
    """
    points = landmarks[aam.point_index_] if len(landmarks) != len(aam.mean_shape_) else landmarks
    params = aam.encode(image, points)
    placement = aam.placement_for(points)
    height, width = image.shape[:2]
    return aam.render(params, (width, height), placement), params, placement


def region_masks(aam: AAM, params: np.ndarray, placement: np.ndarray, size: tuple[int, int]) -> dict[str, np.ndarray]:
    """Where each region of the rendered face lies: ``face`` (the inner face mesh), ``head`` (face
    and extension: hair, ears, neck), ``mouth`` (the opening between the inner lips, where the
    teeth show), each ndarray (H, W) bool for ``size`` (width, height)."""
    width, height = size
    shape, _ = aam.decode(params)
    image_shape = apply(placement, shape)
    triangles = aam.reference_.triangles
    face_labels = rasterise(image_shape, triangles, (width, height))
    face = face_labels >= 0
    head = face.copy()
    if aam.extension_ is not None:
        # The extension's mesh numbers the face's vertices first, then its own (as render does).
        ext_mesh = np.vstack([image_shape, apply(placement, aam.extension_shape(params))])
        head |= rasterise(ext_mesh, aam.extension_["reference"].triangles, (width, height)) >= 0
    mouth = np.zeros_like(face)
    inner = aam.groups_.get("lips_inner")
    if inner:
        polygon = np.round(image_shape[inner]).astype(np.int32)
        cv2.fillPoly(mouth.view(np.uint8), [polygon], 1)
    return {"face": face, "head": head, "mouth": mouth}


@dataclass
class FrameFidelity:
    """Fidelity of one reconstructed frame.

    ssim, psnr : over the head's box (dB for PSNR)
    interior : mean absolute RGB error inside the head, away from every outline band
    bands : mean absolute RGB error within ``BAND`` px of each outline in ``OUTLINES`` (face: the
        inner face's outline, where it meets the extension or the backdrop; mouth: the inner lips,
        around the teeth; backdrop: the head's outline against the backdrop)
    """

    ssim: float
    psnr: float
    interior: float
    bands: dict[str, float]


def frame_fidelity(aam: AAM, image: np.ndarray, landmarks: np.ndarray) -> FrameFidelity:
    """Reconstruct a recorded frame (:func:`reconstruct`) and score it against the recording."""
    rendered, params, placement = reconstruct(aam, image, landmarks)
    height, width = image.shape[:2]
    masks = region_masks(aam, params, placement, (width, height))
    ys, xs = np.nonzero(masks["head"])
    box = (
        max(int(xs.min()) - BAND, 0),
        max(int(ys.min()) - BAND, 0),
        min(int(xs.max()) + BAND + 1, width),
        min(int(ys.max()) + BAND + 1, height),
    )
    error = np.abs(rendered.astype(float) - image.astype(float)).mean(axis=2)
    bands = {
        "face": outline_band(masks["face"], BAND),
        "mouth": outline_band(masks["mouth"], BAND) if masks["mouth"].any() else np.zeros_like(masks["face"]),
        "backdrop": outline_band(masks["head"], BAND),
    }
    interior = masks["head"] & ~np.logical_or.reduce(list(bands.values()))
    return FrameFidelity(
        ssim=ssim(image, rendered, box),
        psnr=psnr(image, rendered, box),
        interior=float(error[interior].mean()),
        bands={name: float(error[band].mean()) if band.any() else float("nan") for name, band in bands.items()},
    )
