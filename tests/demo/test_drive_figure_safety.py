"""The drive's picture marks the safety stops where the vehicle was when the gate went to SOFT_STOP or ESTOP."""

from __future__ import annotations

import numpy as np

from lab.harness.drive_figure import DriveTrace, drive_figure, safety_stop_points
from tests.conftest import plane_scenario


def test_safety_stops_are_placed_at_the_sample_nearest_their_time(tmp_path):
    t = np.arange(50) * 0.1  # a sample every 0.1 s, x = 2·t
    trace = DriveTrace(2.0 * t, np.full(50, 30.0), np.full(50, 2.0), t)
    events = [(1_000_000_000, "transition", "DISENGAGED -> ENGAGED: engage request"),  # no stop
              (2_040_000_000, "transition", "ENGAGED -> SOFT_STOP: plan stale"),  # 2.04 s: nearest sample 2.0 s
              (3_960_000_000, "transition", "SOFT_STOP -> ESTOP: e-stop pressed"),  # 3.96 s: nearest 4.0 s
              (4_500_000_000, "fault", "-> ESTOP in a fault's words")]  # not a transition: no stop
    np.testing.assert_allclose(safety_stop_points(trace, events), [[4.0, 30.0], [8.0, 30.0]])  # x = 2·t
    assert len(safety_stop_points(DriveTrace(trace.x_m, trace.y_m, trace.speed_mps), events)) == 0  # no times
    plain = drive_figure(plane_scenario(cross_slope_deg=5.0), trace, None, None, "plane", tmp_path / "plain.png")
    marked = drive_figure(plane_scenario(cross_slope_deg=5.0), trace, None, None, "plane", tmp_path / "marked.png",
                          events)
    assert marked.read_bytes() != plain.read_bytes()  # the two markers drawn
