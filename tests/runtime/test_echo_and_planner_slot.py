"""udp_multicast's own-frame echoes are dropped; the planner slot survives a failing or slow planner."""

from __future__ import annotations

import itertools
import threading
import time

import can
import numpy as np

from planning.planner import PlannerInputs
from planning.route.reference_planner import RouteTrajectoryPlanner
from vehicle.runtime.echo_filter import EchoSuppressingBus
from vehicle.runtime.planner_slot import PlannerSlot

_names = itertools.count()


def test_own_frames_coming_back_are_dropped_and_others_pass():
    channel = f"echo-{next(_names)}"
    # receive_own_messages=True makes the virtual bus echo like udp_multicast does.
    raw = can.Bus(interface="virtual", channel=channel, receive_own_messages=True)
    other = can.Bus(interface="virtual", channel=channel)
    bus = EchoSuppressingBus(raw)
    try:
        mine = [can.Message(arbitration_id=0x100, data=bytes([k, 0, 0, 0, 0, 0, k % 16, k]), is_extended_id=False)
                for k in range(5)]
        for m in mine:
            bus.send(m)
        other.send(can.Message(arbitration_id=0x200, data=bytes(8), is_extended_id=False))
        got = []
        while (m := bus.recv(timeout=0.05)) is not None:
            got.append(m.arbitration_id)
        assert got == [0x200]  # 5 echoes dropped, the other node's frame delivered
        assert bus.echoes_dropped == 5
        # The same id and payload from another node after our echo was consumed is not an echo.
        other.send(can.Message(arbitration_id=0x100, data=mine[0].data, is_extended_id=False))
        assert bus.recv(timeout=0.05).arbitration_id == 0x100
    finally:
        raw.shutdown()
        other.shutdown()


class _Raising:
    def plan(self, inputs, now_ns):
        raise RuntimeError("planner bug")


def test_inline_slot_counts_a_raising_planner_and_keeps_no_plan():
    slot = PlannerSlot(_Raising(), 100_000_000)
    slot.offer(PlannerInputs(0.0, 0.0, 0.0, 0.0), 0)
    assert slot.latest() is None and slot.failures == 1 and slot.last_error == "RuntimeError: planner bug"


def test_inline_slot_plans_every_period_only():
    route = np.array([[0.0, 0.0], [100.0, 0.0]])
    slot = PlannerSlot(RouteTrajectoryPlanner(route), 100_000_000)
    for k in range(25):  # 25 cycles of 10 ms = 250 ms: plans at 0, 100, 200 ms
        slot.offer(PlannerInputs(1.0, 0.0, 0.0, 0.0), k * 10_000_000)
    assert slot.plans == 3 and slot.latest()[1] == 200_000_000


def test_threaded_slot_keeps_the_last_good_plan_while_the_planner_stalls():
    route = np.array([[0.0, 0.0], [100.0, 0.0]])
    stall = threading.Event()

    class Stalling(RouteTrajectoryPlanner):
        def plan(self, inputs, now_ns):
            if stall.is_set():
                time.sleep(0.5)
                return None
            return super().plan(inputs, now_ns)

    slot = PlannerSlot(Stalling(route), 20_000_000, threaded=True)
    try:
        slot.offer(PlannerInputs(1.0, 0.0, 0.0, 0.0), 0)
        deadline = time.monotonic() + 2.0
        while slot.latest() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        assert slot.latest() is not None
        stall.set()
        time.sleep(0.1)  # a plan already in flight may still land
        frozen = slot.latest()[1]
        plans = slot.plans
        time.sleep(0.6)  # 30 periods of 20 ms
        # No new plan while stalled: the stamp stops advancing, so the gate sees the plan's age grow.
        assert slot.latest()[1] == frozen and slot.plans == plans and slot.failures >= 1
    finally:
        slot.close()


def test_slot_prepares_each_new_plan_before_the_loop_can_read_it():
    route = np.array([[0.0, 0.0], [100.0, 0.0]])
    seen = []
    slot = PlannerSlot(RouteTrajectoryPlanner(route), 100_000_000, prepare=lambda plan: seen.append((plan, slot.latest())))
    for k in range(15):  # plans at 0 and 100 ms
        slot.offer(PlannerInputs(1.0, 0.0, 0.0, 0.0), k * 10_000_000)
    assert len(seen) == 2 == slot.plans  # one prepare per plan made
    assert seen[0][1] is None and seen[1][1][0] is seen[0][0]  # each prepared while the previous plan was the latest
    assert slot.latest()[0] is seen[1][0]  # and then published


def test_a_failing_prepare_is_a_failed_plan_not_a_dead_slot():
    route = np.array([[0.0, 0.0], [100.0, 0.0]])

    def refuse(plan):
        raise ValueError("the tracker refuses this plan")

    slot = PlannerSlot(RouteTrajectoryPlanner(route), 100_000_000, prepare=refuse)
    for k in range(15):  # plan attempts at 0 and 100 ms: both prepared, both refused
        slot.offer(PlannerInputs(1.0, 0.0, 0.0, 0.0), k * 10_000_000)
    assert slot.plans == 0 and slot.failures == 2 and slot.latest() is None  # none published, each counted
    assert slot.last_error == "ValueError: the tracker refuses this plan"
