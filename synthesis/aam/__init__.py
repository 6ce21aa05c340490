"""Active appearance models with the paper's extensions (section 3)."""

from synthesis.aam.io import load_model, save_model
from synthesis.aam.model import AAM, KINDS
from synthesis.aam.training import TrainingSet

__all__ = ["AAM", "KINDS", "TrainingSet", "load_model", "save_model"]
