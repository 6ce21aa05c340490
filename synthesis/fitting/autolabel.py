"""Landmarks without hand labels: dlib finds the face and its 68 iBUG points on frames spread
over the recording, and the frames that cover its poses and mouth shapes become the labels a
person-specific AAM is built from (``recording.track_recording`` then tracks every frame).

dlib is an optional extra (``pip install .[landmarks]``: PyPI ``dlib-bin`` and
``face-recognition-models``). Its 68-point shape model is trained on the iBUG 300-W images, whose
terms allow research use only: the landmarks it gives are fine for studies, but a product sold
on them needs a model trained on data licensed for that (hand labels avoid the question).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from synthesis.errors import UsageError

INSTALL_HINT = (
    "finding landmarks automatically needs dlib: pip install '.[landmarks]' (dlib-bin and "
    "face-recognition-models), or give hand-labelled frames with --labels DIR"
)
# iBUG 68-point indices and the project's 106-point indices of the same points: the face edge,
# brows and nose are point for point; of the eyes and lips, the corners and the middles.
SHARED_68_106 = (
    *((k, k) for k in range(36)),
    (36, 36), (39, 41), (42, 46), (45, 51),  # eye corners
    (48, 56), (51, 60), (54, 64), (57, 68),  # outer lip: corners, top and bottom middles
    (60, 72), (62, 75), (64, 78), (66, 81),  # inner lip
)  # fmt: skip


def shared_point_errors(found: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """How far each of the shared points of a 68-point frame ``found`` (68, 2) lies from the same
    point of the project's 106-point ``truth`` (106, 2), as a fraction of the truth's inter-ocular
    distance: ndarray (48,), in ``SHARED_68_106``'s order."""
    from synthesis.fitting.evaluation import interocular
    from synthesis.pointsets import scheme_for

    ibug, ours = np.array(SHARED_68_106).T
    return np.linalg.norm(found[ibug] - truth[ours], axis=1) / interocular(truth, scheme_for(106).groups)


class LandmarkDetector:
    """dlib's HOG face detector and 68-point shape predictor, loaded once."""

    def __init__(self, upsample: int = 1):
        try:
            import dlib
            import face_recognition_models
        except ImportError as error:
            raise UsageError(INSTALL_HINT) from error
        self._faces = dlib.get_frontal_face_detector()
        self._points = dlib.shape_predictor(face_recognition_models.pose_predictor_model_location())
        self.upsample = upsample

    def detect(self, frame: np.ndarray) -> np.ndarray | None:
        """The 68 points of the largest face in ``frame`` (uint8 RGB (height, width, 3)), as
        ndarray (68, 2) of 0-based pixel coordinates, or None when no face is found."""
        image = np.ascontiguousarray(frame)
        faces = self._faces(image, self.upsample)
        if not faces:
            return None
        face = max(faces, key=lambda r: r.width() * r.height())
        shape = self._points(image, face)
        return np.array([[p.x, p.y] for p in shape.parts()], float)


def automatic_labels(
    video: Path,
    n_frames: int = 24,
    candidates: int = 150,
    progress: Callable[[int], None] | None = None,
    on_start: Callable[[int], None] | None = None,
    detector: LandmarkDetector | None = None,
) -> dict[int, np.ndarray]:
    """Labelled frames for ``video`` found by dlib: {frame index: ndarray (68, 2)}.

    Up to ``candidates`` frames spread evenly over the video are searched; of those with a face,
    ``n_frames`` are kept by farthest-point sampling of their aligned shapes, so that the labels
    span the recording's head poses and mouth shapes rather than its most common frame.
    """
    from synthesis.aam.training import farthest_point_sample
    from synthesis.media import stream_video, video_info

    detector = detector or LandmarkDetector()
    try:
        total = video_info(video)["frames"]
    except ValueError as error:
        raise UsageError(f"{error}: give a video file that ffmpeg can read") from error
    stride = max(1, -(-total // candidates))
    if on_start is not None:
        on_start(-(-total // stride))
    _, frames = stream_video(video)
    found: dict[int, np.ndarray] = {}
    for index, frame in enumerate(frames):
        if index % stride:
            continue
        points = detector.detect(frame)
        if points is not None:
            found[index] = points
        if progress is not None:
            progress(1)
    if len(found) < 2:
        raise UsageError(
            f"no face found in {video} ({len(found)} of the frames searched): check that the face is in view, "
            "or give hand-labelled frames with --labels DIR"
        )
    indices = sorted(found)
    chosen = farthest_point_sample(np.stack([found[i] for i in indices]), min(n_frames, len(indices)))
    return {indices[k]: found[indices[k]] for k in sorted(chosen)}


def labels_for(
    video: Path,
    labels_dir: Path | None,
    progress: Callable[[int], None] | None = None,
    on_start: Callable[[int], None] | None = None,
) -> tuple[dict[int, np.ndarray], str]:
    """The labelled frames of ``video``: the hand labels in ``labels_dir``, which win, or those
    dlib finds (``automatic_labels``) when it is None; and how to name them in messages."""
    if labels_dir is not None:
        from synthesis.pointsets import read_labelled_frames

        return read_labelled_frames(labels_dir), f"the labels in {labels_dir}"
    return automatic_labels(
        video, progress=progress, on_start=on_start
    ), f"the landmarks found automatically in {video}"
