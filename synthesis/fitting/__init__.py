"""Fitting AAMs to images and tracking faces through video."""

from synthesis.fitting.fitter import AAMFitter, FitResult

__all__ = ["AAMFitter", "FitResult"]
