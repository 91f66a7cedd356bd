"""Human-like cost weight learning (paper §4.2, eqs. 16–21): the weights under which the planner's
candidates agree with the network's predicted trajectory, solved over the last N frames with L-BFGS-B,
in a thread of its own (async_weights.py)."""

from planning.weights.mixture_loss import mixture_loss
from planning.weights.trajectory_distance import trajectory_distances
from planning.weights.weight_config import WeightConfig
from planning.weights.weight_frame import WeightFrame
from planning.weights.weight_solver import WeightSolution, WeightSolver

__all__ = ["WeightConfig", "WeightFrame", "WeightSolution", "WeightSolver", "mixture_loss", "trajectory_distances"]
