"""What a viewer sees, measured with an instrument that is not the model: dlib's 68 iBUG points
found on rendered frames, and face measures read from them.

The same detector reads the actor's recordings and the voice's synthesized clips, so the two are
compared on equal terms; nothing here looks at AAM parameters or at the actor's own landmarks.
Lengths are in pixels of the frame (the lip gap, as a viewer sees it at the clip's size) or in
inter-ocular distances (IOD, so that head size and distance do not count); head pose is read from
the points' geometry as proxies of yaw, pitch and roll, which grow monotonically with the angles
(their spread is compared between recordings and synthesis, not converted to degrees).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

# iBUG 68-point indices.
FACE_EDGE_LEFT, FACE_EDGE_RIGHT, NOSE_TIP = 0, 16, 30
LEFT_EYE, RIGHT_EYE = list(range(36, 42)), list(range(42, 48))
BROWS = list(range(17, 27))
MOUTH_CORNERS = [48, 54]
OUTER_LIP_MIDDLES = [51, 57]
INNER_UPPER, INNER_LOWER = [61, 62, 63], [67, 66, 65]  # paired top to bottom
EYELID_PAIRS = [(37, 41), (38, 40), (43, 47), (44, 46)]

BILABIALS = ("p", "b", "m")
LABIODENTALS = ("f", "v")


def base_phone(name: str) -> str:
    """A phone's name without stress marks: ``"'a"`` -> ``"a"``."""
    return name.lstrip("',%=")


@dataclass
class FaceMeasures:
    """Per-frame measures of one clip, each ndarray (n_frames,) (NaN where no face was found).

    lip_gap : inner-lip opening in pixels (mean of the three inner-lip pairs)
    yaw, pitch, roll : head-pose proxies (yaw: the nose tip's offset from the face edges' midpoint
        over the face width; pitch: the nose tip's height between the eye line and the mouth
        corners; roll: the eye line's angle, degrees)
    brow_height : brows above the eye line, IOD
    eye_opening : eyelid gap, IOD
    corner_height : mouth corners above the lip middles' midpoint, IOD (a smile raises it)
    position_x, position_y : the eyes' midpoint in the frame, pixels (the head's position)
    """

    lip_gap: np.ndarray
    yaw: np.ndarray
    pitch: np.ndarray
    roll: np.ndarray
    brow_height: np.ndarray
    eye_opening: np.ndarray
    corner_height: np.ndarray
    position_x: np.ndarray
    position_y: np.ndarray

    @classmethod
    def from_points(cls, points: np.ndarray) -> FaceMeasures:
        """Measures of frames' 68 points, ndarray (n_frames, 68, 2) (NaN rows for missed frames)."""
        points = np.asarray(points, float)
        axis = points[:, RIGHT_EYE].mean(1) - points[:, LEFT_EYE].mean(1)
        middle = 0.5 * (points[:, RIGHT_EYE].mean(1) + points[:, LEFT_EYE].mean(1))
        upright = aligned_shapes(points)
        inner_gap = np.linalg.norm(points[:, INNER_LOWER] - points[:, INNER_UPPER], axis=2).mean(1)
        edge_mid = 0.5 * (upright[:, FACE_EDGE_LEFT, 0] + upright[:, FACE_EDGE_RIGHT, 0])
        width = upright[:, FACE_EDGE_RIGHT, 0] - upright[:, FACE_EDGE_LEFT, 0]
        mouth_y = upright[:, MOUTH_CORNERS, 1].mean(1)
        lids = np.stack([np.linalg.norm(upright[:, a] - upright[:, b], axis=1) for a, b in EYELID_PAIRS], 1)
        return cls(
            lip_gap=inner_gap,
            yaw=(upright[:, NOSE_TIP, 0] - edge_mid) / width,
            pitch=upright[:, NOSE_TIP, 1] / mouth_y,
            roll=np.degrees(np.arctan2(axis[:, 1], axis[:, 0])),
            brow_height=-upright[:, BROWS, 1].mean(1),
            eye_opening=lids.mean(1),
            corner_height=upright[:, OUTER_LIP_MIDDLES, 1].mean(1) - mouth_y,
            position_x=middle[:, 0],
            position_y=middle[:, 1],
        )


def detect_clip(frames: Iterable[np.ndarray], detector=None) -> np.ndarray:
    """dlib's 68 points on every frame: ndarray (n_frames, 68, 2), NaN for frames without a face.

    Parameters
    ----------
    frames : iterable of ndarray (height, width, 3), uint8 RGB
    detector : synthesis.fitting.autolabel.LandmarkDetector, optional
        Without upsampling by default: a face fills most of these frames.
    """
    from synthesis.fitting.autolabel import LandmarkDetector

    detector = detector or LandmarkDetector(upsample=0)
    found = []
    for frame in frames:
        points = detector.detect(frame)
        found.append(np.full((68, 2), np.nan) if points is None else points)
    return np.stack(found)


def phone_frames(phones, fps: float, n_frames: int, names: tuple[str, ...]) -> np.ndarray:
    """The frame at the middle of every phone in ``names`` (stress ignored): ndarray of int.

    ``phones`` are objects with ``name``, ``start`` and ``end`` (seconds), or (name, start, end, ...)
    tuples.
    """
    out = []
    for phone in phones:
        name, start, end = (phone.name, phone.start, phone.end) if hasattr(phone, "name") else phone[:3]
        if base_phone(name) in names:
            out.append(min(int(0.5 * (start + end) * fps), n_frames - 1))
    return np.array(out, int)


def silence_frames(phones, fps: float, n_frames: int) -> np.ndarray:
    """The frames of the leading and trailing silences (phone ``_``): ndarray of int."""
    rows = [(p.name, p.start, p.end) if hasattr(p, "name") else p[:3] for p in phones]
    times = (np.arange(n_frames) + 0.5) / fps
    keep = np.zeros(n_frames, bool)
    for name, start, end in (rows[0], rows[-1]):
        if name.startswith("_"):
            keep |= (times >= start) & (times < end)
    return np.nonzero(keep)[0]


def aligned_shapes(points: np.ndarray) -> np.ndarray:
    """Frames' 68 points with translation, scale and roll removed (eye line horizontal, IOD 1):
    ndarray (n_frames, 68, 2), the expression and articulation left for a classifier to read."""
    left, right = points[:, LEFT_EYE].mean(1), points[:, RIGHT_EYE].mean(1)
    axis = right - left
    iod = np.linalg.norm(axis, axis=1)
    angle = np.arctan2(axis[:, 1], axis[:, 0])
    cos, sin = np.cos(-angle)[:, None], np.sin(-angle)[:, None]
    centred = points - (0.5 * (left + right))[:, None]
    rotated = np.stack(
        [cos * centred[..., 0] - sin * centred[..., 1], sin * centred[..., 0] + cos * centred[..., 1]], -1
    )
    return rotated / iod[:, None, None]


def clip_expression_features(points: np.ndarray) -> np.ndarray:
    """One clip's features for emotion recognition: the mean and standard deviation over its
    frames of every aligned point, and of the head-pose proxies: ndarray (4 * 68 + 6,)."""
    found = ~np.isnan(points).any(axis=(1, 2))
    shapes = aligned_shapes(points[found]).reshape(int(found.sum()), -1)
    measures = FaceMeasures.from_points(points[found])
    pose = np.stack([measures.yaw, measures.pitch, measures.roll], 1)
    return np.concatenate([shapes.mean(0), shapes.std(0), pose.mean(0), pose.std(0)])
