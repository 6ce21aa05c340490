"""Tracking a face through video: warm-started fits, failure detection and re-initialisation.

Each frame starts from the previous frame's fit and runs only the fine levels. A frame has failed
when its fit residual exceeds a threshold learned from the labelled frames, or when the face's
scale jumps; the tracker then starts again from a face detection with every level. Labelled
frames keep their labels (they are the user's ground truth) and re-seed the tracker.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from synthesis.aam.extension import extend_modes
from synthesis.aam.procrustes import apply, similarity
from synthesis.fitting.detection import BoxToShape, detect_faces
from synthesis.fitting.fitter import AAMFitter, FitResult
from synthesis.fitting.shape_model import shape_size


@dataclass
class Track:
    """A tracked video.

    Attributes
    ----------
    landmarks : ndarray of shape (n_frames, n_points, 2)
        Every point of the labelling scheme in each frame, in pixels.
    params : ndarray of shape (n_frames, n_modes)
        The AAM's parameters of each frame (encoded from the tracked landmarks).
    fit_error : ndarray of shape (n_frames,)
        The fit residual (grey levels, 0-255) outside the appearance subspace.
    reinitialised : ndarray of shape (n_frames,), bool
        Frames where the tracker started again from a detection (the first frame included when
        it is not labelled).
    lost : ndarray of shape (n_frames,), bool
        Frames whose fit still failed after re-initialisation (their landmarks repeat the last good
        frame's, so downstream code sees a plausible shape, but they should not be trusted).
    fps : float
    """

    landmarks: np.ndarray
    params: np.ndarray
    fit_error: np.ndarray
    reinitialised: np.ndarray
    lost: np.ndarray
    fps: float

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays of TRACK.npz (docs/cli.md)."""
        return {
            "landmarks": self.landmarks.astype(np.float32),
            "params": self.params.astype(np.float32),
            "fit_error": self.fit_error.astype(np.float32),
            "reinitialised": self.reinitialised,
            "lost": self.lost,
            "fps": np.array(self.fps),
        }


class FaceTracker:
    """Track one face with an AAM.

    Parameters
    ----------
    fitter : AAMFitter
        Already fitted to the model.
    n_points : int
        Points in the labelling scheme; the model's vertices are ``fitter.model_.point_index_``.
    max_scale_change : float
        A frame whose face scale differs from the previous frame's by more than this factor failed.
    residual_factor : float
        A frame failed when its residual exceeds this multiple of the labelled frames' worst one...
    min_threshold : float
        ... or this many grey levels, whichever is larger...
    min_threshold : float
        ... or this many grey levels, whichever is larger.

    Attributes
    ----------
    threshold_ : float
        Residual above which a frame has failed.
    box_to_shape_ : BoxToShape
    extra_ : tuple of (ndarray, ndarray, ndarray) or None
        Points of the scheme that are not model vertices (hair, ears, neck), predicted from the
        model's parameters as in eq. (10): their indices, mean and modes in the model frame.
    """

    def __init__(
        self,
        fitter: AAMFitter,
        n_points: int,
        max_scale_change: float = 1.25,
        residual_factor: float = 3.0,
        min_threshold: float = 15.0,
    ):
        self.fitter, self.n_points = fitter, n_points
        self.max_scale_change, self.residual_factor = max_scale_change, residual_factor
        self.min_threshold = min_threshold

    def fit(self, images: list[np.ndarray], landmarks: list[np.ndarray]) -> FaceTracker:
        """Calibrate failure detection, the detector's box and the extra points on labelled frames.

        Parameters
        ----------
        images : list of ndarray of shape (H, W, 3)
        landmarks : list of ndarray of shape (n_points, 2)
        """
        model = self.fitter.model_
        vertices = [np.asarray(points)[model.point_index_] for points in landmarks]
        residuals = [self.fitter.residual(image, shape) for image, shape in zip(images, vertices, strict=True)]
        # A model built from few frames reproduces them almost exactly, so their residuals say
        # little about other frames: a floor well above what a converged fit leaves on the
        # default actor (3-9 grey levels) and well below what a fit off by a tenth of the face
        # leaves (30-50).
        self.threshold_ = max(self.residual_factor * max(residuals), self.min_threshold)
        self.box_to_shape_ = BoxToShape.learn(images, vertices) or BoxToShape.default()
        self.extra_ = self._learn_extra(images, landmarks)
        return self

    def _learn_extra(self, images, landmarks):
        model = self.fitter.model_
        extra = np.setdiff1d(np.arange(self.n_points), model.point_index_)
        if not len(extra):
            return None
        coefficients, shapes = [], []
        for image, points in zip(images, landmarks, strict=True):
            points = np.asarray(points, float)
            to_model = similarity(points[model.point_index_], model.mean_shape_)
            coefficients.append(model.encode(image, points))
            shapes.append(apply(to_model, points[extra]).ravel())
        mean, modes = extend_modes(np.stack(shapes), np.stack(coefficients))
        return extra, mean, modes

    def start_from_detection(self, image: np.ndarray) -> np.ndarray | None:
        """A start shape (V, 2) from the largest detected face, or None when there is none."""
        boxes = detect_faces(image)
        if not len(boxes):
            return None
        return self.box_to_shape_.place(self.fitter.model_.mean_shape_, boxes[0])

    def track(
        self,
        frames: Iterable[np.ndarray],
        fps: float,
        labels: dict[int, np.ndarray] | None = None,
        start: np.ndarray | None = None,
        progress: Callable[[int], None] | None = None,
    ) -> Track:
        """Track every frame.

        Parameters
        ----------
        frames : iterable of ndarray of shape (H, W, 3), uint8 RGB
        fps : float
        labels : dict of int to ndarray of shape (n_points, 2), optional
            Hand-labelled frames by index: kept as they are, and used to re-seed the tracker.
        start : ndarray of shape (V, 2), optional
            Where to start on the first frame (all levels); by default a face detection.
        progress : callable, optional
            Called with 1 after each frame.
        """
        labels = labels or {}
        model = self.fitter.model_
        out_points, out_params, out_error, out_reinit, out_lost = [], [], [], [], []
        previous = before = None
        for index, image in enumerate(frames):
            reinitialised = lost = False
            points = None
            if index in labels:
                points = np.asarray(labels[index], float)
                shape = points[model.point_index_]
                residual = self.fitter.residual(image, shape)
            else:
                if previous is None and start is not None:
                    result = self.fitter.align(image, start)
                    result = None if result.residual > self.threshold_ else result
                else:
                    result = self._follow(image, previous, before)
                if result is None:
                    reinitialised = True
                    result = self._from_detection(image)
                if result is None:
                    lost = True
                    shape = previous if previous is not None else self._centred_mean(image)
                    residual = self.fitter.residual(image, shape)
                else:
                    shape, residual = result.shape, result.residual
            params = model.encode(image, shape)
            if points is None:
                points = self._all_points(shape, params)
            if not lost:
                before, previous = previous, shape
            out_points.append(points)
            out_params.append(params)
            out_error.append(residual)
            out_reinit.append(reinitialised)
            out_lost.append(lost)
            if progress is not None:
                progress(1)
        if not out_points:
            raise ValueError("the video has no frames")
        return Track(
            np.stack(out_points),
            np.stack(out_params),
            np.array(out_error),
            np.array(out_reinit),
            np.array(out_lost),
            float(fps),
        )

    def _follow(self, image, previous, before) -> FitResult | None:
        """Fit warm-started from the last frames; None when that fails (or there is no last frame).

        The cheap path first: the finest level only, from the shape predicted by constant
        velocity. If that fails, the fine levels from the previous shape itself.
        """
        if previous is None:
            return None
        predicted = previous if before is None else previous + (previous - before)
        finest = slice(len(self.fitter.levels_) - 1, None)
        result = self.fitter.align(image, predicted, levels=finest)
        if not self._failed(result, previous):
            return result
        fine = slice(1, None) if self.fitter.rigid[0] and len(self.fitter.levels_) > 1 else None
        result = self.fitter.align(image, previous, levels=fine)
        return None if self._failed(result, previous) else result

    def _from_detection(self, image) -> FitResult | None:
        start = self.start_from_detection(image)
        if start is None:
            return None
        result = self.fitter.align(image, start)
        return None if result.residual > self.threshold_ else result

    def _failed(self, result, previous: np.ndarray) -> bool:
        if result.residual > self.threshold_:
            return True
        ratio = shape_size(result.shape) / shape_size(previous)
        return not (1 / self.max_scale_change <= ratio <= self.max_scale_change)

    def _centred_mean(self, image: np.ndarray) -> np.ndarray:
        mean = self.fitter.model_.mean_shape_
        height, width = image.shape[:2]
        return mean - mean.mean(0) + (width / 2, height / 2)

    def _all_points(self, shape: np.ndarray, params: np.ndarray) -> np.ndarray:
        model = self.fitter.model_
        points = np.zeros((self.n_points, 2))
        points[model.point_index_] = shape
        if self.extra_ is not None:
            extra, mean, modes = self.extra_
            to_image = similarity(model.mean_shape_, shape)
            points[extra] = apply(to_image, (mean + params @ modes).reshape(-1, 2))
        return points
