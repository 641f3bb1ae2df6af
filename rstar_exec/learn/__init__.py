"""Learning mode selection from terrain and body state (seeds 000 and 001): the pure core.

Seed 000's learner: :class:`PiecewiseConstantQ` (eq. 3-6), :func:`fitted_q_iteration`
(Alg. 1) and :func:`select_features` (Alg. 2); seed 001's :class:`GaussianProcessQ`
with :func:`rq_ard_kernel`. No I/O here: data collection, model
products and evaluation are shells around it.
"""

from rstar_exec.learn.fqi import FittedQ, fitted_q_iteration
from rstar_exec.learn.gp import GaussianProcessQ, rq_ard_kernel
from rstar_exec.learn.pwc import PiecewiseConstantQ
from rstar_exec.learn.selection import (
    FeatureSelection,
    Stage,
    discounted_returns,
    select_features,
)

__all__ = [
    "FeatureSelection",
    "FittedQ",
    "GaussianProcessQ",
    "PiecewiseConstantQ",
    "Stage",
    "discounted_returns",
    "fitted_q_iteration",
    "rq_ard_kernel",
    "select_features",
]
