"""The shape side of fitting: an orthonormal basis of global similarity plus the AAM's shape modes.

Following Matthews & Baker (2004), the image shape is the reference shape s0 moved by the model's
deformation modes and a global similarity, and the similarity is made *linear* by four basis
vectors (scale, rotation, x and y translation of s0) orthonormalised together with the modes. The
inverse-compositional Jacobian is then the same for every frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synthesis.aam.procrustes import apply, similarity


@dataclass
class ShapeBasis:
    """Reference shape with similarity and deformation bases, all orthonormal.

    Attributes
    ----------
    mean : ndarray of shape (V, 2)
        s0 in the coordinates of one fitting level's reference frame.
    basis : ndarray of shape (4 + n_modes, 2V)
        Rows 0-3 span the similarity transforms of s0; the rest are the deformation modes with
        that span projected out. Rows are orthonormal.
    sd : ndarray of shape (n_modes,)
        Standard deviation of each deformation coordinate over the training shapes.
    """

    mean: np.ndarray
    basis: np.ndarray
    sd: np.ndarray

    @classmethod
    def build(cls, mean: np.ndarray, modes: np.ndarray, training: np.ndarray | None = None) -> ShapeBasis:
        """Orthonormalise similarity and deformation directions at ``mean``.

        Parameters
        ----------
        mean : ndarray of shape (V, 2)
        modes : ndarray of shape (n_modes, 2V)
            Shape directions in the same coordinates (need not be orthonormal).
        training : ndarray of shape (n, V, 2), optional
            Training shapes (any position, scale and rotation), to measure each coordinate's spread.
        """
        mean = np.asarray(mean, float)
        centred = mean - mean.mean(0)
        rotated = np.column_stack([-centred[:, 1], centred[:, 0]])
        ones = np.zeros_like(mean)
        similarity_rows = [centred.ravel(), rotated.ravel(), (ones + (1, 0)).ravel(), (ones + (0, 1)).ravel()]
        stacked = np.vstack([*similarity_rows, np.asarray(modes, float)])
        q, r = np.linalg.qr(stacked.T)
        # Drop directions that the similarity span (or earlier modes) already covers.
        keep = np.abs(np.diag(r)) > 1e-8 * np.abs(np.diag(r)).max()
        keep[:4] = True
        basis = q[:, keep].T
        n_modes = len(basis) - 4
        if training is not None and len(training):
            aligned = np.stack([apply(similarity(t, mean), t).ravel() for t in np.asarray(training, float)])
            coords = (aligned - mean.ravel()) @ basis[4:].T
            sd = np.maximum(coords.std(0), 1e-6)
        else:
            sd = np.full(n_modes, np.inf)
        return cls(mean, basis, sd)

    @property
    def n_params(self) -> int:
        return len(self.basis)

    def project(self, shape: np.ndarray, limit: float | None = 3.0) -> tuple[np.ndarray, np.ndarray]:
        """The nearest shape the model can make: similarity alignment, then the deformation modes.

        Parameters
        ----------
        shape : ndarray of shape (V, 2)
            In image coordinates.
        limit : float, optional
            Clip each deformation coordinate to this many standard deviations.

        Returns
        -------
        shape : ndarray of shape (V, 2)
            The model's shape in image coordinates.
        linear : ndarray of shape (2, 2)
            The similarity's linear part, reference frame -> image.
        """
        # Written out for (V, 2) arrays: this runs every iteration, and the general similarity()
        # costs more in call overhead than in arithmetic.
        centre = shape.mean(0)
        centred = shape - centre
        mean_centred = self._mean_centred
        norm = float(np.sum(centred * centred))
        a = float(np.sum(centred * mean_centred)) / norm
        b = float(np.sum(centred[:, 0] * mean_centred[:, 1] - centred[:, 1] * mean_centred[:, 0])) / norm
        to_model = np.array([[a, -b], [b, a]])
        normalised = centred @ to_model.T  # about the mean shape's centroid
        coords = self.deformation @ (normalised - mean_centred).ravel()
        if limit is not None and self._bounded:
            np.clip(coords, -limit * self.sd, limit * self.sd, out=coords)
        model_shape = mean_centred + (coords @ self.deformation).reshape(-1, 2)
        to_image = np.array([[a, b], [-b, a]]) / (a * a + b * b)
        return model_shape @ to_image.T + centre, to_image

    @property
    def deformation(self) -> np.ndarray:
        """The deformation rows of the basis: ndarray of shape (n_modes, 2V)."""
        return self.basis[4:]

    def __post_init__(self):
        self._mean_centred = self.mean - self.mean.mean(0)
        self._bounded = bool(np.isfinite(self.sd).all())


def shape_size(shape: np.ndarray) -> float:
    """Root-mean-square distance of a shape's points (V, 2) from their centroid."""
    return float(np.sqrt(np.mean(np.sum((shape - shape.mean(0)) ** 2, axis=1))))
