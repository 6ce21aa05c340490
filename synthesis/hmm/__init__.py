"""Statistical synthesis of AAM parameter trajectories (paper section 4)."""

from synthesis.hmm.mlpg import DELTA_WINDOW, mlpg, mlpg_dense

__all__ = ["DELTA_WINDOW", "mlpg", "mlpg_dense"]
