"""The behaviours β_e of paper §4.3.1 as end-state constraints, relative to the start bin.

The paper names no behaviours; issue #5 asks for keep, accelerate, decelerate, stop, left/right turns at
several curvatures and left/right lateral shifts. Every behaviour ends on a bin (the smooth-transition
constraint T), so the end of one primitive is the start of another:

=================  ===========================  =================================================
name               end speed bin                end curvature bin / pose
=================  ===========================  =================================================
keep               same                         same (the optimum is the constant-speed arc)
accelerate         one bin up                   same
decelerate         one bin down                 same
stop               0 m/s                        same
turn_left          same                         one bin to the left  (κ index + 1)
turn_right         same                         one bin to the right (κ index − 1)
turn_left_sharp    same                         two bins to the left
turn_right_sharp   same                         two bins to the right
shift_left         same                         same; end pose = keep arc's end moved lateral_shift_m
shift_right        same                         to the left / right along its normal, same heading
accelerate_strong  two bins up                  same
decelerate_strong  two bins down                same
=================  ===========================  =================================================

With 1 m/s bins and 3 s primitives, "accelerate" alone gains 1 m/s per 3 s (0.33 m/s²): a plan that
continues its primitives exactly (planning/primitive_planner.py stitches) would take 15 s to reach 5 m/s.
The two-bin behaviours (0.67 m/s² mean) let it use the tracked vehicle's 0.8 m/s² acceleration and brake
as the route's speed profile asks.

At 0 m/s a turn only changes the curvature state (the vehicle does not move: the path has zero length).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class BehaviourSpec:
    """End-state rule. ``speed_step``: bins up (+) or down (−), or None for "end at 0 m/s" (stop).
    ``shift_sign``: +1 left, −1 right, 0 none."""

    name: str
    speed_step: int | None
    curvature_step: int
    shift_sign: int = 0


BEHAVIOURS: dict[str, BehaviourSpec] = {
    spec.name: spec
    for spec in (
        BehaviourSpec("keep", 0, 0),
        BehaviourSpec("accelerate", +1, 0),
        BehaviourSpec("decelerate", -1, 0),
        BehaviourSpec("stop", None, 0),
        BehaviourSpec("turn_left", 0, +1),
        BehaviourSpec("turn_right", 0, -1),
        BehaviourSpec("turn_left_sharp", 0, +2),
        BehaviourSpec("turn_right_sharp", 0, -2),
        BehaviourSpec("shift_left", 0, 0, +1),
        BehaviourSpec("shift_right", 0, 0, -1),
        BehaviourSpec("accelerate_strong", +2, 0),
        BehaviourSpec("decelerate_strong", -2, 0),
    )
}


def end_bin(spec: BehaviourSpec, speed_idx: int, curvature_idx: int) -> tuple[int, int]:
    """(end speed index, end curvature index), possibly outside the bin range (the caller reports it)."""
    end_speed = 0 if spec.speed_step is None else speed_idx + spec.speed_step
    return end_speed, curvature_idx + spec.curvature_step
