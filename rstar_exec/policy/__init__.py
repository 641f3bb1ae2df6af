"""Mode-selection policies of seed 002: R* (p-R*), ε-R*, and the MAB baselines.

Pure: no I/O, no global random state (randomised policies take a seeded
``numpy.random.Generator``). Scalar forms are for the executive; batched forms
(``rstar_exec.policy.batched``) advance N replicas in lockstep for Monte-Carlo.
"""

from rstar_exec.policy.bandits import EpsilonGreedyBandit, NonStationaryBandit
from rstar_exec.policy.config import RStarConfig
from rstar_exec.policy.factory import PolicySpec, make_policy, policy_from_snapshot
from rstar_exec.policy.protocol import Policy
from rstar_exec.policy.rstar import EpsilonRStar, RStar, StepInfo

__all__ = [
    "EpsilonGreedyBandit",
    "EpsilonRStar",
    "NonStationaryBandit",
    "Policy",
    "PolicySpec",
    "RStar",
    "RStarConfig",
    "StepInfo",
    "make_policy",
    "policy_from_snapshot",
]
