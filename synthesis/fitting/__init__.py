"""Fitting AAMs to images and tracking faces through video (docs/fitting.md)."""

from synthesis.fitting.fitter import AAMFitter, FitResult
from synthesis.fitting.trackfile import load_track, save_track
from synthesis.fitting.tracking import FaceTracker, Track

__all__ = ["AAMFitter", "FaceTracker", "FitResult", "Track", "load_track", "save_track"]
