"""Finding the face to start from: OpenCV's bundled Haar cascade, and a start shape from its box.

The box a detector draws and the landmarks a person labels relate by a fixed offset and scale;
that relation is learned from the labelled frames themselves when there are any (so a start from
a detection sits where the fitter's basin is), and otherwise taken from the mean shape's extent.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path

import cv2
import numpy as np

from synthesis.fitting.shape_model import shape_size

CASCADE = "haarcascade_frontalface_default.xml"


def detect_faces(image: np.ndarray) -> np.ndarray:
    """Face boxes in an RGB image, largest first: ndarray of shape (n, 4) of (x, y, width, height)."""
    grey = cv2.cvtColor(np.asarray(image, np.uint8), cv2.COLOR_RGB2GRAY)
    smallest = max(24, min(grey.shape) // 10)
    boxes = _cascade().detectMultiScale(grey, scaleFactor=1.1, minNeighbors=4, minSize=(smallest, smallest))
    boxes = np.asarray(boxes, float).reshape(-1, 4)
    return boxes[np.argsort(-boxes[:, 2] * boxes[:, 3])]


@cache
def _cascade() -> cv2.CascadeClassifier:
    classifier = cv2.CascadeClassifier(str(Path(cv2.data.haarcascades) / CASCADE))
    if classifier.empty():
        raise RuntimeError(f"OpenCV's {CASCADE} could not be loaded from {cv2.data.haarcascades}")
    return classifier


@dataclass
class BoxToShape:
    """Where the mean shape goes for a detected box.

    Attributes
    ----------
    offset : ndarray of shape (2,)
        The shape's centroid minus the box's centre, in box widths.
    scale : float
        The shape's size (root-mean-square distance from its centroid) in box widths.
    """

    offset: np.ndarray
    scale: float

    @classmethod
    def learn(cls, images: list[np.ndarray], shapes: list[np.ndarray]) -> BoxToShape | None:
        """The average relation over labelled frames whose face the detector finds; None if none."""
        offsets, scales = [], []
        for image, shape in zip(images, shapes, strict=True):
            for x, y, width, height in detect_faces(image):
                centre = np.array([x + width / 2, y + height / 2])
                # The detection must be this face: its centre inside the labelled shape's box.
                if np.all(centre >= shape.min(0)) and np.all(centre <= shape.max(0)):
                    offsets.append((shape.mean(0) - centre) / width)
                    scales.append(shape_size(shape) / width)
                    break
        if not offsets:
            return None
        return cls(np.median(offsets, axis=0), float(np.median(scales)))

    @classmethod
    def default(cls) -> BoxToShape:
        """A relation that suits OpenCV's frontal-face cascade on a landmarked face: the box
        spans the brows to the chin, and the landmarks' spread is about a third of its width."""
        return cls(np.array([0.0, 0.05]), 0.32)

    def place(self, mean: np.ndarray, box: np.ndarray) -> np.ndarray:
        """The mean shape (V, 2) scaled and moved (not rotated) to suit ``box`` (x, y, w, h)."""
        x, y, width, height = box
        centre = np.array([x + width / 2, y + height / 2]) + self.offset * width
        centred = mean - mean.mean(0)
        return centred * (self.scale * width / shape_size(mean)) + centre
