"""One resolution level of the fitter: reference frame, template, appearance subspace, descent matrix.

Everything that the inverse-compositional algorithm can compute once is computed here, when the
fitter is built: the template's gradient, the warp Jacobian at the reference shape, the
steepest-descent images with the appearance subspace projected out, and the Gauss-Newton descent
matrix (Baker & Matthews 2001; Matthews & Baker 2004, "project-out" IC).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np

from synthesis.aam.reference import ReferenceFrame
from synthesis.fitting.shape_model import ShapeBasis


@dataclass
class Level:
    """Precomputed quantities of one level.

    Attributes
    ----------
    image_scale : float
        The input image is resized by this factor (1 or a power of 1/2) before this level samples it.
    frame : ReferenceFrame
        P pixels on the reference shape at this level.
    shapes : ShapeBasis
        Similarity and deformation bases in the frame's coordinates (K = 4 + n_modes parameters).
    template : ndarray of shape (3P,), float32
        The AAM's mean appearance on this frame.
    appearance : ndarray of shape (3P, m)
        Orthonormal basis of the AAM's appearance modes on this frame.
    descent : ndarray of shape (K, 3P), float32
        ``H^-1 SD^T``: maps the image error to the parameter update.
    pair_vertex, pair_triangle : ndarray of shape (3T,), int
        Vertex-triangle incidences, for composing warps (each vertex averages its triangles' maps).
    jacobian_x, jacobian_y : ndarray of shape (P, K), float32
        dW/dp at each pixel (x and y components), at the reference shape.
    gradient_x, gradient_y : ndarray of shape (1 + m, 3P), float32
        Image gradients of the template and of each appearance basis vector.
    """

    image_scale: float
    frame: ReferenceFrame
    shapes: ShapeBasis
    template: np.ndarray
    appearance: np.ndarray
    descent: np.ndarray
    pair_vertex: np.ndarray
    pair_triangle: np.ndarray
    jacobian_x: np.ndarray
    jacobian_y: np.ndarray
    gradient_x: np.ndarray
    gradient_y: np.ndarray

    @classmethod
    def build(
        cls,
        model,
        image_scale: float,
        training_shapes: np.ndarray | None = None,
        rigid: bool = False,
        stride: int = 1,
    ) -> Level:
        """A level of ``model`` (an :class:`~synthesis.aam.AAM`) at ``image_scale`` of full resolution.

        Parameters
        ----------
        training_shapes : ndarray of shape (n, V, 2), optional
            Training shapes (any position and scale), to bound the deformation coordinates.
        rigid : bool
            Fit the similarity only (the mean shape moved as a whole): few parameters, hard to
            confuse with each other, for the first, coarsest stage.
        stride : int
            Use every ``stride``-th pixel of the frame (in raster order). Gradients are still
            taken on the whole frame; the level then samples and multiplies 1/stride of the data.
        """
        full = model.reference_
        frame = ReferenceFrame.build(full.shape * image_scale, full.triangles)
        modes = model.shape_modes_[:0] if rigid else model.shape_modes_
        shapes = ShapeBasis.build(frame.shape, modes * image_scale, training_shapes)
        # The AAM's appearance, resampled onto this level's pixels (blurred first when coarser, as
        # the image will be).
        positions = frame.source_positions(full.shape).astype(np.float32)
        vectors = [model.mean_appearance_, *model.appearance_modes_]
        resampled = np.stack([_resample(full.to_image(v), positions, image_scale).ravel() for v in vectors])
        template = resampled[0].astype(np.float32)
        appearance, _ = np.linalg.qr(resampled[1:].T.astype(float))
        jacobian = _warp_jacobian(frame, shapes.basis)
        steepest = _steepest_descent(frame, template, jacobian)
        # Kept for the alternating refinement, which rebuilds the steepest-descent images from
        # the gradient of the current appearance (the template and each appearance direction).
        gradients = [_gradient(frame, v) for v in (template, *appearance.T.astype(np.float32))]
        if stride > 1:
            keep = np.arange(0, frame.n_pixels, stride)
            rows = (keep[:, None] * 3 + np.arange(3)).ravel()
            frame = ReferenceFrame(
                frame.shape,
                frame.triangles,
                frame.size,
                frame.pixels[keep],
                frame.pixel_triangle[keep],
                frame.barycentric[keep],
            )
            template, steepest, jacobian = template[rows], steepest[rows], jacobian[keep]
            appearance, _ = np.linalg.qr(resampled[1:, rows].T.astype(float))
            gradients = [(gx[rows], gy[rows]) for gx, gy in gradients]
        # Project out the appearance subspace: the fit then ignores appearance variation.
        steepest -= appearance @ (appearance.T @ steepest)
        hessian = steepest.T @ steepest
        descent = np.linalg.solve(hessian, steepest.T).astype(np.float32)
        triangles = np.asarray(full.triangles)
        return cls(
            image_scale,
            frame,
            shapes,
            template,
            appearance.astype(np.float32),
            descent,
            triangles.ravel(),
            np.repeat(np.arange(len(triangles)), 3),
            np.ascontiguousarray(jacobian[:, 0, :], np.float32),
            np.ascontiguousarray(jacobian[:, 1, :], np.float32),
            np.stack([g[0] for g in gradients]).astype(np.float32),
            np.stack([g[1] for g in gradients]).astype(np.float32),
        )

    def solve(self, sampled: np.ndarray) -> tuple[np.ndarray, float]:
        """The parameter update and the fit residual for the image sampled on the frame.

        Parameters
        ----------
        sampled : ndarray of shape (3P,), float32

        Returns
        -------
        update : ndarray of shape (K,)
        residual : float
            Root-mean-square of the error outside the appearance subspace, in grey levels.
        """
        error = sampled - self.template
        # One product gives both the update and the appearance coordinates; the basis is
        # orthonormal, so |e - A A^T e|^2 = |e|^2 - |A^T e|^2.
        both = self.stacked @ error
        update, inside = both[: self.shapes.n_params], both[self.shapes.n_params :]
        outside = max(float(error @ error) - float(inside @ inside), 0.0)
        return update.astype(float), float(np.sqrt(outside / len(error)))

    def solve_alternating(self, sampled: np.ndarray) -> tuple[np.ndarray, float]:
        """As :meth:`solve`, for the alternating inverse-compositional algorithm.

        The appearance is estimated first (its coordinates are ``A^T e``), then the
        steepest-descent images and the Hessian are rebuilt from that appearance's gradient
        rather than the mean's, with the appearance subspace projected out. Slower (the Hessian
        is recomputed) but free of project-out's bias where the face looks unlike the mean.
        """
        error = sampled - self.template
        coords = self.appearance_t @ error
        outside = error - self.appearance @ coords
        weights = np.concatenate([[1.0], coords]).astype(np.float32)
        n_pixels = len(self.jacobian_x)
        grad_x = (weights @ self.gradient_x).reshape(n_pixels, 3)
        grad_y = (weights @ self.gradient_y).reshape(n_pixels, 3)
        # The steepest-descent image of pixel p, channel c is gx[p,c] Jx[p] + gy[p,c] Jy[p]; summing
        # over channels first gives the Hessian from three per-pixel weights, without ever forming
        # the (3P, K) images.
        jx, jy = self.jacobian_x, self.jacobian_y
        xx = np.einsum("pc,pc->p", grad_x, grad_x)[:, None]
        xy = np.einsum("pc,pc->p", grad_x, grad_y)[:, None]
        yy = np.einsum("pc,pc->p", grad_y, grad_y)[:, None]
        hessian = jx.T @ (xx * jx + xy * jy) + jy.T @ (xy * jx + yy * jy)
        # Projecting out the appearance: subtract (A^T SD)^T (A^T SD), A^T SD from the same sums.
        basis = self.appearance_t.reshape(len(coords), n_pixels, 3)
        inside = np.einsum("mpc,pc->mp", basis, grad_x) @ jx + np.einsum("mpc,pc->mp", basis, grad_y) @ jy
        hessian = hessian - inside.T @ inside
        residual = outside.reshape(n_pixels, 3)
        gradient = jx.T @ np.einsum("pc,pc->p", grad_x, residual) + jy.T @ np.einsum("pc,pc->p", grad_y, residual)
        update = np.linalg.solve(hessian.astype(float), gradient.astype(float))
        return update, float(np.sqrt(float(outside @ outside) / len(error)))

    @cached_property
    def stacked(self) -> np.ndarray:
        """The descent matrix over the appearance basis's transpose: ndarray (K + m, 3P), float32."""
        return np.ascontiguousarray(np.vstack([self.descent, self.appearance.T]), np.float32)

    @cached_property
    def appearance_t(self) -> np.ndarray:
        """The appearance basis transposed, contiguous: ndarray (m, 3P), float32."""
        return self.stacked[self.shapes.n_params :]

    @cached_property
    def vertex_degree(self) -> np.ndarray:
        """Triangles meeting at each vertex: ndarray of shape (V,) (every composition divides by it)."""
        return np.bincount(self.pair_vertex, minlength=len(self.frame.shape))


def _resample(image: np.ndarray, positions: np.ndarray, image_scale: float) -> np.ndarray:
    # The blur the image will have seen, in full-resolution pixels: about half a pixel of the
    # coarser grid from the pyramid's halving.
    sigma = 0.5 / image_scale if image_scale < 1 else 0.0
    if sigma > 0:
        image = cv2.GaussianBlur(image, (0, 0), sigma)
    return cv2.remap(image, positions[None, :, 0], positions[None, :, 1], cv2.INTER_LINEAR)[0]


def _gradient(frame: ReferenceFrame, appearance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Image gradient (x, y) of an appearance on the frame: two ndarrays of shape (3P,)."""
    image = frame.to_image(appearance)
    gx = cv2.Sobel(image, cv2.CV_32F, 1, 0, ksize=3) / 8
    gy = cv2.Sobel(image, cv2.CV_32F, 0, 1, ksize=3) / 8
    xs, ys = frame.pixels[:, 0], frame.pixels[:, 1]
    return gx[ys, xs].ravel(), gy[ys, xs].ravel()


def _warp_jacobian(frame: ReferenceFrame, basis: np.ndarray) -> np.ndarray:
    """dW/dp at each pixel, the barycentric blend of its triangle's vertex directions: (P, 2, K)."""
    vertex_basis = basis.reshape(len(basis), -1, 2)
    corners = frame.triangles[frame.pixel_triangle]  # (P, 3)
    return np.einsum("pj,kpjd->pdk", frame.barycentric, vertex_basis[:, corners, :])


def _steepest_descent(frame: ReferenceFrame, template: np.ndarray, jacobian: np.ndarray) -> np.ndarray:
    """Steepest-descent images ``grad A0 . dW/dp`` at the reference shape: ndarray (3P, K).

    ``jacobian`` is dW/dp of every pixel, ndarray of shape (P, 2, K).
    """
    grad_x, grad_y = (g.reshape(-1, 3).astype(float) for g in _gradient(frame, template))
    steepest = grad_x[:, :, None] * jacobian[:, None, 0, :] + grad_y[:, :, None] * jacobian[:, None, 1, :]
    return steepest.reshape(-1, jacobian.shape[2])
