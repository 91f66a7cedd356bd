"""E-stop silence, the two choices measured in the lockstep HIL: the e-stop unit's ESTOP frames stop arriving
(its radio out of range, its power lost) while the vehicle cruises at 5 m/s.

- ``[safety] estop_silence = "soft_stop"`` (the default): a stale ESTOP is a stale input like any other, and
  the gate ramps the tracks down jerk-limited — the vehicle keeps its line and its load while it stops;
- ``"estop"``: the silence counts as a press, at once — for a vehicle whose operator's e-stop radio is the
  safety function (its silence must stop it as surely as its button).

Measured from the last ESTOP frame to standstill (< 0.05 m/s), 2026-12-24: soft_stop 3.85 s and 10.4 m,
estop 3.67 s and 9.6 m, from 5.00 m/s. Close, because the simulated drives decelerate at their 1.5 m/s²
limit either way: "estop" saves the ramp's jerk-limited start, and on a vehicle whose ECU brakes harder on
ENABLE 0 it saves more. The test asserts the bounds and prints the figures (docs/hil.md quotes them)."""

from __future__ import annotations

import numpy as np
import pytest

from lab.harness.lockstep_run import Run
from vehicle.runtime.runtime_config import SafetyConfig

ESTOP_ID = 0x080


def _stop_after_silence(choice: str) -> tuple[str, float, float, float]:
    r = Run(safety=SafetyConfig(engage_when_ready=True, estop_silence=choice))
    try:
        r.run(9.0)
        v0 = r.trace[-1]["speed"]
        assert r.trace[-1]["state"] == "ENGAGED" and v0 > 4.0
        silent_from = r.hil.now_ns
        r.hil.feedback_filter = lambda msg, now_ns: None if msg.arbitration_id == ESTOP_ID else msg
        r.run(8.0)
        rows = [row for row in r.trace if row["t_ns"] >= silent_from]
        stand = next(row for row in rows if row["speed"] < 0.05)
        distance = float(sum(np.hypot(*(b["truth_xy"] - a["truth_xy"])) for a, b in zip(rows, rows[1:])
                             if b["t_ns"] <= stand["t_ns"]))
        # the last ESTOP frame came at most one 50 ms cycle before the silence began
        seconds = (stand["t_ns"] - silent_from) / 1e9
        reason = next(d for t, n, d in r.controller.stats.events if n == "transition" and t >= silent_from)
        return reason, v0, seconds, distance
    finally:
        r.close()


def test_a_silent_estop_unit_ramps_down_by_default():
    reason, v0, seconds, distance = _stop_after_silence("soft_stop")
    # stale after 3 × 50 ms = 150 ms; then the ramp: 5 m/s at ≤ 1.5 m/s² with jerk limits, ~3.5–4 s
    assert reason.startswith("ENGAGED -> SOFT_STOP: inputs stale or invalid (ESTOP"), reason
    assert 3.0 <= seconds <= 4.5 and 7.0 <= distance <= 12.0, (seconds, distance)
    print(f"estop_silence soft_stop: from {v0:.2f} m/s, standstill {seconds:.2f} s and {distance:.1f} m after the "
          f"last ESTOP frame")


def test_a_silent_estop_unit_stops_at_once_where_its_radio_is_the_safety_function():
    reason, v0, seconds, distance = _stop_after_silence("estop")
    assert reason.startswith("ENGAGED -> ESTOP: e-stop unit silent: ESTOP 160 ms old (limit 150 ms)"), reason
    soft = _stop_after_silence("soft_stop")
    # ENABLE 0 at once: the ECU brakes at the drive's own deceleration (1.5 m/s² in the simulator, the gate's
    # ramp limit too) — shorter than the ramp by its jerk-limited start
    assert seconds < soft[2] and distance < soft[3], (seconds, distance, soft)
    print(f"estop_silence estop: from {v0:.2f} m/s, standstill {seconds:.2f} s and {distance:.1f} m after the last "
          f"ESTOP frame (soft_stop: {soft[2]:.2f} s, {soft[3]:.1f} m)")


@pytest.mark.parametrize("bad", ["halt", 1, None])
def test_an_unknown_choice_is_refused_by_name(bad):
    import pydantic

    with pytest.raises(pydantic.ValidationError, match="estop_silence"):
        SafetyConfig(estop_silence=bad)
