"""The roll limit on a real elevation model with side slopes: matplotlib's Jacksboro fault DEM (3 arc-second
cells; the simulated 320 m window around its centre has a median slope of 20°), driven end to end by
`offroad demo` on the Embree caster.

- A route across side slopes of up to 13.6° (within the planner's 15° limit, so the route check passes)
  reaches its goal, and the vehicle's true roll stays within the limit.
- A route forced (``--force-route``) from side slopes of ≤ 12° onto one of 21.6–23.6° stands short of it
  within the limit. Before the roll limit was a hard filter read on the ground plane of the measured
  attitude near the vehicle (planning/candidate_stages.py), the same drive rolled to 18.6°: where no
  candidate was within the limit all were kept, and M_h — blind under the vehicle — let a creep and a turn
  on the spot read ~0° where the vehicle rolled through 16–20°.

The roll is the simulator's own, from /ground_truth/pose in the drive's log, not the summary's.
"""

from __future__ import annotations

import contextlib
import io
import os
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from mcap.reader import make_reader
from scipy.spatial.transform import Rotation

from offroad.main import main
from sim_bridge.scenario_source import load_scenario
from sim_bridge.sim_config import SimConfig
from sim_bridge.simulated_vehicle import ATTITUDE_NOISE_RAD
from sim_bridge.terrain.side_slope import route_side_slopes

DEM = Path(matplotlib.get_data_path()) / "sample_data" / "jacksboro_fault_dem.npz"
ROLL_LIMIT_DEG = 15.0  # [planner] max_roll_deg's default
# The planner acts on the measured attitude (the simulated INS: σ = 0.002 rad = 0.115° per axis), so the true
# roll may pass the limit by its noise before the planner sees it: 3σ = 0.34° (measured: 15.01° at most).
ROLL_MARGIN_DEG = 3 * float(np.rad2deg(ATTITUDE_NOISE_RAD))
ACROSS = "100,216;170,167"  # 85 m across side slopes of 10–13.6°
FORCED = "151,107;82,116"  # 69 m: ≤ 12° for its first 35 m, 21.6–23.6° over its last 20 m


def true_rolls_deg(out: Path) -> np.ndarray:
    """|roll| of every /ground_truth/pose in the drive's log files (ZYX Euler angles of the body)."""
    rolls = []
    for path in sorted(out.glob("*.mcap")):
        with open(path, "rb") as f:
            for _, _, message in make_reader(f).iter_messages(topics=["/ground_truth/pose"]):
                pose = PoseInFrame()
                pose.ParseFromString(message.data)
                q = pose.pose.orientation
                rolls.append(Rotation.from_quat([q.x, q.y, q.z, q.w]).as_euler("ZYX", degrees=True)[2])
    return np.abs(np.asarray(rolls))


def route_rolls_deg(route: str) -> tuple[np.ndarray, np.ndarray]:
    """(metres along, roll) of the route's own side slope every metre (sim_bridge/terrain/side_slope.py), on
    the demo's terrain."""
    heightmap = load_scenario(str(DEM), SimConfig().terrain, route=route).heightmap
    xy = np.array([[float(v) for v in p.split(",")] for p in route.split(";")])
    slopes = route_side_slopes(heightmap, xy, track_gauge_m=2.0)
    return slopes.along_m, slopes.roll_deg


def drive(tmp_path: Path, route: str, seconds: float, *extra: str) -> tuple[int, str, Path]:
    """``offroad demo`` of the DEM along ``route`` on the Embree caster: (exit status, what it printed, log dir)."""
    config = tmp_path / "embree.toml"
    config.write_text('[lidar]\ncaster = "embree"\n')
    out = tmp_path / "logs"
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed), contextlib.redirect_stderr(printed):
        code = main(["demo", "--scenario", os.fspath(DEM), "--route", route, "--config", os.fspath(config),
                     "--max-time", str(seconds), "--out", os.fspath(out), "--no-progress", *extra])
    return code, printed.getvalue(), out


@pytest.mark.slow
def test_a_route_across_side_slopes_reaches_its_goal_within_the_roll_limit(tmp_path):
    _, roll = route_rolls_deg(ACROSS)
    assert 12.0 < roll.max() < ROLL_LIMIT_DEG  # side slopes, within the limit: the route check lets it drive
    code, printed, out = drive(tmp_path, ACROSS, 45.0)
    assert code == 0, printed  # the goal, 85 m away, is reached at ~3.5 m/s in under 45 s
    rolls = true_rolls_deg(out)
    assert len(rolls) > 200  # 10 Hz over > 20 s of driving
    assert rolls.max() <= ROLL_LIMIT_DEG + ROLL_MARGIN_DEG, f"rolled to {rolls.max():.2f}°"
    assert rolls.max() > 10.0  # it drove the side slopes, not around them


@pytest.mark.slow
def test_a_route_forced_onto_a_steeper_side_slope_stands_short_of_it_within_the_roll_limit(tmp_path):
    along, roll = route_rolls_deg(FORCED)
    assert roll[along <= 35.0].max() < 12.5 and roll[along >= along[-1] - 20.0].min() > 20.0  # gentle, then > 20°
    code, printed, out = drive(tmp_path, FORCED, 35.0, "--force-route")
    assert "warning: the route crosses a" in printed and "driven anyway (--force-route)" in printed
    assert code == 1, printed  # the goal lies on the 23.6° slope: not reached
    rolls = true_rolls_deg(out)
    assert rolls.max() <= ROLL_LIMIT_DEG + ROLL_MARGIN_DEG, f"rolled to {rolls.max():.2f}°"
