"""Problem enumeration for the default configuration: index order, names, reasons and targets by hand."""

import math

import pytest

from lab.primitive_build.problems import enumerate_problems, keep_arc_end
from lab.primitive_build.vehicle_models import make_model
from planning.primitives.config import PrimitiveConfig

CFG = PrimitiveConfig()


@pytest.fixture(scope="module")
def tracked():
    return {p.name: p for p in enumerate_problems(CFG, make_model("tracked", CFG))}


def test_count_and_index_order():
    problems = enumerate_problems(CFG, make_model("wheeled", CFG))
    assert len(problems) == 9 * 5 * 12  # speed × curvature × behaviour
    p = problems[(3 * 5 + 2) * 12 + 1]  # p = (speed · 5 + curvature) · 12 + behaviour
    assert (p.speed_idx, p.curvature_idx, p.behaviour_idx) == (3, 2, 1)
    assert p.name == "accelerate@v=3.00m/s,k=+0.00/m" and (p.end_speed_idx, p.end_curvature_idx) == (4, 2)


def test_structural_reasons(tracked):
    assert tracked["decelerate@v=0.00m/s,k=+0.00/m"].reason == "no speed bin below 0.00 m/s"
    # v²κ = 49 · 0.1 = 4.9 m/s² > 3
    assert tracked["keep@v=7.00m/s,k=+0.10/m"].reason == \
        "start state outside bounds: lateral_accel_mps2 4.900 beyond 3.000"
    # outer track 8.333 · (1 + 0.04 · 1.111) = 8.704 m/s > 8.333 (v²κ = 2.78 is within 3)
    assert tracked["keep@v=8.33m/s,k=+0.04/m"].reason == \
        "start state outside bounds: track_speed_right_mps 8.704 beyond 8.333"
    # turning from straight into 0.1 1/m at 6 m/s: v²κ = 36 · 0.1 = 3.6 m/s² at the end
    assert tracked["turn_left_sharp@v=6.00m/s,k=+0.00/m"].reason == \
        "end state outside bounds: lateral_accel_mps2 3.600 beyond 3.000"
    assert tracked["keep@v=3.00m/s,k=+0.04/m"].reason is None


def test_wheeled_has_no_track_limit():
    wheeled = {p.name: p for p in enumerate_problems(CFG, make_model("wheeled", CFG))}
    assert wheeled["keep@v=8.33m/s,k=+0.04/m"].reason is None  # v²κ = 2.78 ≤ 3, δ = atan(0.112) ≤ 0.6


def test_shift_targets(tracked):
    # straight at 2 m/s: keep ends at (6, 0, 0); the left shift target is 1 m to the left
    assert tracked["shift_left@v=2.00m/s,k=+0.00/m"].shift_target == pytest.approx((6.0, 1.0, 0.0, 0.0, 1.0))
    # on the 0.1 1/m arc: s = 6 m, θ = 0.6; arc end (sin 0.6 / 0.1, (1 − cos 0.6) / 0.1) = (5.6464, 1.7466),
    # right shift: minus the left normal (−sin 0.6, cos 0.6) = (−0.5646, 0.8253) → (6.2111, 0.9213)
    x, y, th = keep_arc_end(2.0, 0.1, 3.0)
    assert (x, y, th) == pytest.approx((math.sin(0.6) / 0.1, (1 - math.cos(0.6)) / 0.1, 0.6))
    t = tracked["shift_right@v=2.00m/s,k=+0.10/m"].shift_target
    assert t == pytest.approx((x + math.sin(0.6), y - math.cos(0.6), 0.6, -math.sin(0.6), math.cos(0.6)))
