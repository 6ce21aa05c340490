"""Tracking a user's recording: labelled frames -> person-specific AAM -> fitter -> every frame.

This is what ``track`` and ``import-recording`` share; the paper did the same with 71
hand-labelled frames and about a million tracked ones.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from synthesis.errors import UsageError
from synthesis.fitting.fitter import AAMFitter
from synthesis.fitting.tracking import FaceTracker, Track
from synthesis.media import stream_video
from synthesis.pointsets import PointScheme, scheme_for

DEFAULT_MODES = 17


@dataclass
class TrackedRecording:
    """A tracked video with what it was tracked from."""

    track: Track
    scheme: PointScheme
    size: tuple[int, int]
    labelled: list[int]
    model: object


def track_recording(
    video: Path,
    labels: dict[int, np.ndarray],
    labels_dir: Path,
    model=None,
    n_modes: int = DEFAULT_MODES,
    refine: int = 0,
    progress: Callable[[int], None] | None = None,
    on_start: Callable[[int], None] | None = None,
) -> TrackedRecording:
    """Track every frame of ``video``.

    Parameters
    ----------
    video : Path
        Anything ffmpeg reads.
    labels : dict of int to ndarray of shape (n_points, 2)
        A few hand-labelled frames of ``video`` by index (:func:`~synthesis.pointsets.read_labelled_frames`).
    labels_dir : Path
        Where they were read from, for messages.
    model : AAM, optional
        Fit this model instead of building a person-specific one from the labelled frames.
    n_modes : int
        Modes of the model built from the labels (fewer when there are few labelled frames).
    refine : int
        Alternating inverse-compositional iterations per frame after the project-out fit
        (:class:`AAMFitter`): lower error, lower speed.
    progress : callable, optional
        Called with 1 per tracked frame.
    on_start : callable, optional
        Called with the estimated number of frames, once the labelled frames are read.
    """
    from synthesis.aam import AAM, TrainingSet

    scheme = scheme_for(len(next(iter(labels.values()))), source=f"the labels in {labels_dir}")
    info, images = _labelled_images(video, labels)
    for index, points in labels.items():
        width, height = info["size"]
        if points.min() < -0.5 or points[:, 0].max() > width - 0.5 or points[:, 1].max() > height - 0.5:
            raise UsageError(f"{labels_dir}/{index}.pts has points outside the {width}x{height} video")
    landmarks = list(labels.values())
    if model is None:
        data = TrainingSet.from_labelled(images, landmarks, scheme)
        modes = min(n_modes, len(images) - 1)
        if modes < 1:
            raise UsageError(f"{labels_dir} labels only one frame: label at least 2 (the paper labelled 71)")
        model = AAM("base", modes).fit(data)
    elif int(np.max(model.point_index_)) >= scheme.n_points:
        raise UsageError(
            f"the AAM was built for more points than the labels' {scheme.n_points}: label in the model's scheme"
        )
    fitter = AAMFitter(refine=refine).fit(model, np.stack([points[model.point_index_] for points in landmarks]))
    tracker = FaceTracker(fitter, scheme.n_points).fit(images, landmarks)
    if on_start is not None:
        on_start(info["frames"])
    info, frames = _open(video)
    track = tracker.track(frames, info["fps"], labels=labels, progress=progress)
    tracked = len(track.lost) - len(labels)
    if tracked and track.lost.sum() > tracked / 2:
        raise UsageError(
            f"no face found in {int(track.lost.sum())} of the {tracked} unlabelled frames of {video}: check that the "
            "face is visible and that the labels belong to this video"
        )
    return TrackedRecording(track, scheme, info["size"], sorted(labels), model)


def _open(video: Path):
    try:
        return stream_video(video)
    except ValueError as error:
        raise UsageError(f"{error}: give a video file that ffmpeg can read") from error


def _labelled_images(video: Path, labels: dict[int, np.ndarray]) -> tuple[dict, list[np.ndarray]]:
    """The labelled frames of the video (one decoding pass that keeps only those)."""
    info, frames = _open(video)
    wanted = set(labels)
    found: dict[int, np.ndarray] = {}
    count = 0
    for index, frame in enumerate(frames):
        count = index + 1
        if index in wanted:
            found[index] = frame.copy()
    if count == 0:
        raise UsageError(f"{video}: has no video frames")
    missing = sorted(wanted - set(found))
    if missing:
        raise UsageError(f"{missing[0]}.pts labels frame {missing[0]} but {video} has {count} frames (0-{count - 1})")
    info["frames"] = count
    return info, [found[i] for i in sorted(labels)]
