"""The one planner interface of the 10 Hz slot: ``plan(inputs, now_ns)`` with everything a plan needs in
``inputs`` — the ego estimate and, where the runtime has them, the newest perception maps.

Three planners implement it, each adding one thing: the route planner (a speed profile along the route;
also the primitive planner's reference), the primitive planner (paper §4.3: the costs on the maps choose
among behaviour trajectories) and the human-like planner (paper §4: the CNN-LSTM's prediction sets the
primitive planner's weights). The runtime's perception stage (vehicle/runtime/perception_planner.py)
builds the maps and hands them over in ``inputs.maps``; a planner that does not read maps ignores them.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    import numpy as np

    from perception.ego_state import EgoState
    from perception.grid_geometry import GridGeometry
    from planning.costs.cost_matrix import CostLayers
    from planning.plan_record import PlanRecord
    from planning.timed_trajectory import TimedTrajectory


class EgoMaps(Protocol):
    """A map stack as the planners read it: the layers on their grid, in the ego frame of the pose they were
    built at, and when. perception's MapStack is one; so is a stack replayed from a log."""

    stamp_ns: int
    geometry: GridGeometry
    ego: EgoState
    elevation_m: np.ndarray  # M_h
    roughness_m2: np.ndarray  # M_r

    def layer(self, name: str) -> np.ndarray: ...


@dataclass(frozen=True)
class PlannerInputs:
    """The estimator's ego state at the plan's time (world frame, SI units) and the newest maps."""

    x_m: float
    y_m: float
    yaw_rad: float
    speed_mps: float
    roll_rad: float = 0.0  # from the INS (for levelling the maps)
    pitch_rad: float = 0.0
    yaw_rate_radps: float = 0.0
    maps: EgoMaps | CostLayers | None = None  # the newest map stack (None: none yet, or no LiDAR); CostLayers:
    # bare M_h and M_r (tests, benchmarks)

    def with_maps(self, maps: EgoMaps | CostLayers | None) -> PlannerInputs:
        return replace(self, maps=maps)


class Planner(Protocol):
    def plan(self, inputs: PlannerInputs, now_ns: int) -> TimedTrajectory | None:
        """The plan from ``now_ns`` on, or None where none can be made (the slot counts it; the plan goes
        stale and the safety gate stops the vehicle)."""
        ...

    def last_record(self) -> PlanRecord | None:
        """What the last plan chose and why, for /planning/plan (None: this planner keeps no record)."""
        ...

    def close(self) -> None:
        """Stop the planner's own threads (the weight learner's), if any."""
        ...
