"""stale_inputs_detail: which required message is stale, how old, against which limit; stale_plan_detail:
why the plan is not fresh."""

from can_dbc.packer import CanPacker
from vehicle.can_io.rx_validator import RxValidator
from vehicle.runtime.stop_details import stale_inputs_detail, stale_plan_detail

MS = 1_000_000
STATUS = {"DRIVE_MODE": 1, "VEHICLE_FAULTS": 0, "LEFT_SPEED_MEAS": 0.0, "RIGHT_SPEED_MEAS": 0.0}


def test_names_the_stale_the_missing_and_the_future_and_skips_the_fresh(db):
    rx, packer = RxValidator(db, ["VEHICLE_STATUS", "IMU_RATES", "ESTOP"]), CanPacker(db)
    rx.accept(packer.pack("VEHICLE_STATUS", STATUS), now_ns=1000 * MS)
    rx.accept(packer.pack("ESTOP", {"ESTOP_ACTIVE": 0, "ESTOP_SOURCE": 0}), now_ns=1100 * MS)
    # at 1070 ms: VEHICLE_STATUS 70 ms old (limit 3 × 20 = 60 ms), IMU_RATES never, ESTOP 30 ms in the future
    assert stale_inputs_detail(rx, ["VEHICLE_STATUS", "IMU_RATES", "ESTOP"], 1070 * MS) == (
        "VEHICLE_STATUS 70 ms old (limit 60 ms), IMU_RATES never received, ESTOP received 30 ms after now")
    # at 1120 ms ESTOP is 20 ms old (limit 3 × 50 = 150 ms): fresh, so not named
    assert stale_inputs_detail(rx, ["ESTOP"], 1120 * MS) == ""


def test_the_limit_follows_the_configured_periods(db):
    rx, packer = RxValidator(db, ["VEHICLE_STATUS"], timeout_cycles=10), CanPacker(db)
    rx.accept(packer.pack("VEHICLE_STATUS", STATUS), now_ns=0)
    assert stale_inputs_detail(rx, ["VEHICLE_STATUS"], 200 * MS) == ""  # exactly 10 × 20 ms: still fresh
    assert stale_inputs_detail(rx, ["VEHICLE_STATUS"], 250 * MS) == "VEHICLE_STATUS 250 ms old (limit 200 ms)"


def test_a_stale_plan_says_whether_the_planner_fell_behind_or_the_tracker_refused():
    # no plan at all; a plan 412 ms old against 3 × 100 ms; a fresh one (250 ms) the tracker gave up on
    assert stale_plan_detail(None, 300 * MS, None, 1000 * MS) == "no plan yet"
    assert stale_plan_detail(588 * MS, 300 * MS, None, 1000 * MS) == "newest plan 412 ms old (limit 300 ms)"
    assert stale_plan_detail(750 * MS, 300 * MS, "off the trajectory: 3.1 m from the reference (limit 2.0 m)",
                             1000 * MS) == "tracker: off the trajectory: 3.1 m from the reference (limit 2.0 m)"
    assert stale_plan_detail(700 * MS, 300 * MS, None, 1000 * MS) == ""  # exactly 300 ms: still fresh
