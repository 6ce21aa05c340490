"""Fitting an AAM to an image: multi-resolution project-out inverse-compositional Gauss-Newton.

The project-out inverse-compositional algorithm (Matthews & Baker 2004) keeps the Jacobian and
the Hessian fixed, so an iteration costs one warp of the image onto the reference frame and one
matrix-vector product. The appearance variation is projected out of the error, so it does not bias
the shape. A coarse level (half resolution) widens the basin of convergence; the full level gives
the accuracy.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from synthesis.aam.procrustes import apply, similarity
from synthesis.fitting.levels import Level
from synthesis.geometry import triangle_affines


@dataclass
class FitResult:
    """The outcome of fitting one image.

    Attributes
    ----------
    shape : ndarray of shape (V, 2)
        The model's vertices in the image.
    residual : float
        Root-mean-square error outside the appearance subspace at the full level, in grey levels
        (0-255): the fit-quality measure.
    n_iter : int
        Iterations run, over all levels.
    """

    shape: np.ndarray
    residual: float
    n_iter: int


class AAMFitter:
    """Fit an :class:`~synthesis.aam.AAM` to images.

    Parameters
    ----------
    image_scales : tuple of float
        Resolution of each level, coarse to fine (1.0 is the image itself; others are reached by
        Gaussian halving).
    max_iter : tuple of int
        Iteration limit of each level.
    rigid : tuple of bool, optional
        Levels that fit the similarity only. By default the coarsest does: with four parameters
        it brings a start that is off by a tenth of the face into the basin of the full model,
        which alone tends to trade a vertical offset for a deformation of the mouth. Rigid levels
        do not refine a warm start, so tracking skips them (``levels=``).
    tolerance : float
        Stop a level when no vertex moves more than this many image pixels.
    limit : float
        Deformation coordinates are kept within this many standard deviations of the training shapes.
    stride : tuple of int, optional
        Each level uses every ``stride``-th pixel of its reference frame; by default 2 at full
        resolution without refinement, and 1 elsewhere.
    refine : int
        Iterations of the alternating inverse-compositional algorithm at the finest level after
        the project-out fit: lower error where the face looks unlike the mean appearance, at about
        2 ms an iteration (the Hessian is rebuilt each time).

    Attributes
    ----------
    model_ : AAM
    levels_ : list of Level
    """

    def __init__(
        self,
        image_scales: tuple[float, ...] = (0.25, 0.5, 1.0),
        max_iter: tuple[int, ...] = (10, 10, 10),
        rigid: tuple[bool, ...] | None = None,
        tolerance: float = 0.02,
        limit: float = 3.0,
        refine: int = 0,
        stride: tuple[int, ...] | None = None,
    ):
        if len(image_scales) != len(max_iter):
            raise ValueError(f"{image_scales=} and {max_iter=} must have one entry per level")
        if rigid is not None and len(rigid) != len(image_scales):
            raise ValueError(f"rigid={rigid} must have one entry per level of {image_scales=}")
        if refine < 0:
            raise ValueError(f"{refine=} must be >= 0")
        self.image_scales, self.max_iter, self.tolerance, self.limit = image_scales, max_iter, tolerance, limit
        self.refine = refine
        if stride is None:
            # Neighbouring pixels of the full level carry nearly the same information: half of
            # them give the same accuracy (0.379% against 0.376% of the inter-ocular distance on
            # the default actor's held-out sentences) at 1.25x the tracking speed. The
            # alternating refinement does need them all (its median error rises from 0.29% to
            # 0.31% on half), so with refinement every pixel is used.
            stride = tuple(2 if scale == 1.0 and not refine else 1 for scale in image_scales)
        if len(stride) != len(image_scales):
            raise ValueError(f"stride={stride} must have one entry per level of {image_scales=}")
        self.stride = stride
        if rigid is None:
            rigid = tuple(i == 0 and len(image_scales) > 2 for i in range(len(image_scales)))
        self.rigid = rigid

    def fit(self, model, training_shapes: np.ndarray | None = None) -> AAMFitter:
        """Precompute every level for ``model``.

        Parameters
        ----------
        model : AAM
        training_shapes : ndarray of shape (n, V, 2), optional
            Labelled shapes (the model's vertices), to bound the shape coordinates. Without them
            the coordinates are bounded by the model's own training spread.
        """
        self.model_ = model
        if training_shapes is None:
            # The model's own training frames, decoded: their spread is what the modes can do.
            training_shapes = np.stack([model.decode(c)[0] for c in model.training_params_])
        self.levels_ = [
            Level.build(model, scale, training_shapes, rigid, stride)
            for scale, rigid, stride in zip(self.image_scales, self.rigid, self.stride, strict=True)
        ]
        return self

    def align(self, image: np.ndarray, start: np.ndarray, levels: slice | None = None) -> FitResult:
        """Fit the model to ``image`` from the shape ``start``.

        Parameters
        ----------
        image : ndarray of shape (H, W, 3), uint8 RGB
        start : ndarray of shape (V, 2)
            Initial vertices in the image (the previous frame's fit, or a detection).
        levels : slice, optional
            Which levels to run (for instance ``slice(-1, None)`` for the finest only).
        """
        shape = np.asarray(start, float)
        chosen = range(len(self.levels_))[levels or slice(None)]
        pyramid = image_pyramid(image, tuple(self.image_scales[i] for i in chosen))
        total = 0
        residual = np.inf
        for index, image_at_level in zip(chosen, pyramid, strict=True):
            level = self.levels_[index]
            scale = level.image_scale
            level_shape, n_iter, residual = self._iterate(level, image_at_level, shape * scale, self.max_iter[index])
            if self.refine and index == len(self.levels_) - 1:
                level_shape, residual = self._refine(level, image_at_level, level_shape, residual)
                n_iter += self.refine
            shape = level_shape / scale
            total += n_iter
        return FitResult(shape, residual, total)

    def _iterate(self, level: Level, image: np.ndarray, shape: np.ndarray, max_iter: int):
        frame = level.frame
        tolerance = self.tolerance * level.image_scale
        shape, _ = level.shapes.project(shape, self.limit)
        update, cost = level.solve(frame.sample(image, shape).ravel())
        n_iter = 0
        step = 1.0
        while n_iter < max_iter:
            n_iter += 1
            increment = (update @ level.shapes.basis).reshape(-1, 2)
            new_shape, _ = level.shapes.project(compose(level, shape, step * increment), self.limit)
            new_update, new_cost = level.solve(frame.sample(image, new_shape).ravel())
            if new_cost > cost * 1.001:
                # Gauss-Newton overshot (far from the optimum the linearisation is poor): a shorter
                # step, and when even a short one does not help, this is as good as it gets.
                if step <= 0.25:
                    break
                step /= 2
                continue
            moved = float(np.abs(new_shape - shape).max())
            shape, update, cost = new_shape, new_update, new_cost
            step = min(1.0, step * 2)
            if moved < tolerance:
                break
        return shape, n_iter, cost

    def _refine(self, level: Level, image: np.ndarray, shape: np.ndarray, residual: float):
        """Alternating IC iterations; a step that raises the residual is halved (twice at most)."""
        for _ in range(self.refine):
            update, _ = level.solve_alternating(level.frame.sample(image, shape).ravel())
            increment = (update @ level.shapes.basis).reshape(-1, 2)
            for step in (1.0, 0.5, 0.25):
                candidate, _ = level.shapes.project(compose(level, shape, step * increment), self.limit)
                _, cost = level.solve(level.frame.sample(image, candidate).ravel())
                if cost <= residual:
                    break
            else:
                return shape, residual
            shape, residual = candidate, cost
        return shape, residual

    def residual(self, image: np.ndarray, shape: np.ndarray) -> float:
        """The fit-quality measure of ``shape`` on ``image`` at the full level (grey levels)."""
        level = self.levels_[-1]
        scaled = image_pyramid(image, (level.image_scale,))[0]
        _, cost = level.solve(level.frame.sample(scaled, np.asarray(shape, float) * level.image_scale).ravel())
        return cost


def compose(level: Level, shape: np.ndarray, increment: np.ndarray) -> np.ndarray:
    """The current warp composed with the inverse of the incremental warp, on the vertices.

    ``W(x; p) o W(x; dp)^-1``: the reference vertices moved by ``-increment`` are carried into the
    image by the current piecewise-affine warp. A vertex belongs to several triangles, whose maps
    differ; as Matthews & Baker (2004) do, each vertex averages its triangles' maps. (Carrying the
    increment by the global similarity alone is cheaper, but wrong where the face is far from
    the mean shape, an open mouth for one, and the fit then walks away from the optimum.)

    Parameters
    ----------
    shape : ndarray of shape (V, 2)
        Current vertices in the image.
    increment : ndarray of shape (V, 2)
        The incremental warp's vertex displacements in the reference frame.
    """
    reference = level.frame.shape
    affines = triangle_affines(shape, reference, level.frame.triangles)  # reference -> image
    moved = reference - increment
    pairs_v, pairs_t = level.pair_vertex, level.pair_triangle
    chosen = affines[pairs_t]
    points = moved[pairs_v]
    mapped_x = chosen[:, 0, 0] * points[:, 0] + chosen[:, 0, 1] * points[:, 1] + chosen[:, 0, 2]
    mapped_y = chosen[:, 1, 0] * points[:, 0] + chosen[:, 1, 1] * points[:, 1] + chosen[:, 1, 2]
    counts = level.vertex_degree
    return np.column_stack(
        [
            np.bincount(pairs_v, mapped_x, minlength=len(shape)) / counts,
            np.bincount(pairs_v, mapped_y, minlength=len(shape)) / counts,
        ]
    )


def image_pyramid(image: np.ndarray, scales: tuple[float, ...]) -> list[np.ndarray]:
    """The image as float32 at each scale (1, 1/2, 1/4 ... by repeated Gaussian halving)."""
    base = np.asarray(image, np.float32)
    cache = {1.0: base}
    out = []
    for scale in scales:
        current, value = base, 1.0
        while value > scale + 1e-9:
            value /= 2
            if value not in cache:
                cache[value] = cv2.pyrDown(current)
            current = cache[value]
        out.append(current)
    return out


def place_mean_shape(mean: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The mean shape (V, 2) moved by the similarity that best fits it onto ``target`` (V, 2)."""
    return apply(similarity(mean, target), mean)
