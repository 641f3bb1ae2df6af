"""Mode-selection policies of seed 002: R* (p-R*), ε-R*, and the MAB baselines.

Pure: no I/O, no global random state (randomised policies take a seeded
``numpy.random.Generator``). Scalar forms are for the executive; batched forms
(``rstar_exec.policy.batched``) advance N replicas in lockstep for Monte-Carlo.
"""

from rstar_exec.policy.config import RStarConfig
from rstar_exec.policy.protocol import Policy
from rstar_exec.policy.rstar import EpsilonRStar, RStar, StepInfo

__all__ = ["EpsilonRStar", "Policy", "RStar", "RStarConfig", "StepInfo"]
