"""Controller and simulated vehicle on one python-can ``virtual`` bus, stepped together on the sim clock.

Real CAN frames (packed, counted, CRC'd) cross a real python-can bus between the two, in one process
and deterministically: each 10 ms the vehicle senses and sends its due frames, the controller drains
its side of the bus and answers, the vehicle drains its side. Fault injection for the reliability
tests sits on the wire: ``feedback_filter`` sees every vehicle frame before it is sent (return None to
drop it, or a changed message to corrupt it); ``controller_frozen`` stops the controller answering
(a hung process: the vehicle's frames wait on its side of the bus, as in a stopped process's socket
buffer, and a resumed controller drains them all at once); the e-stop and GNSS faults live in the
vehicle and its configuration.
"""

from __future__ import annotations

import itertools
import time
from collections import deque
from collections.abc import Callable

import can

from sim_bridge.simulated_vehicle import CONTROL_PERIOD_NS, SimulatedVehicle
from vehicle.can_io.transmitter import CanTransmitter, allowed_ids_for_sender

_channels = itertools.count()


def drain(bus: can.BusABC) -> list[can.Message]:
    out = []
    while (msg := bus.recv(timeout=0.0)) is not None:
        out.append(msg)
    return out


class LockstepHil:
    def __init__(self, controller, vehicle: SimulatedVehicle, channel: str | None = None):
        channel = channel or f"hil-{id(self)}-{next(_channels)}"
        self.controller, self.vehicle = controller, vehicle
        self.controller_bus = can.Bus(interface="virtual", channel=channel)
        self.vehicle_bus = can.Bus(interface="virtual", channel=channel)
        self.transmitter = CanTransmitter(self.controller_bus, allowed_ids_for_sender(controller.protocol))
        self.feedback_filter: Callable[[can.Message, int], can.Message | None] | None = None
        self.controller_frozen = False
        self.now_ns = 0
        # the controller's step, timed on this machine: cycles that planned (maps, network, weights inline,
        # planner, control) and those that did not (control alone)
        self.planning_cycle_ms: deque[float] = deque(maxlen=1_000_000)
        self.control_cycle_ms: deque[float] = deque(maxlen=1_000_000)
        self.sent_by_controller: list[can.Message] = []
        self.keep_sent = False
        self.nodes: list = []  # other nodes on the bus (an operator panel): each ``step(now_ns) -> frames``

    def step(self) -> None:
        now = self.now_ns
        for msg in self.vehicle.step(now):
            if self.feedback_filter is not None:
                msg = self.feedback_filter(msg, now)
            if msg is not None:
                self.vehicle_bus.send(msg)
        for node in self.nodes:
            for msg in node.step(now):
                self.vehicle_bus.send(msg)
        if not self.controller_frozen:
            frames = drain(self.controller_bus)
            slot = self.controller.planner
            attempts = slot.plans + slot.failures
            t0 = time.perf_counter()
            out = self.controller.step(frames, now)
            ms = (time.perf_counter() - t0) * 1e3
            (self.planning_cycle_ms if slot.plans + slot.failures != attempts else self.control_cycle_ms).append(ms)
            for msg in out:
                if self.transmitter.send(msg) and self.keep_sent:
                    self.sent_by_controller.append(msg)
        for msg in drain(self.vehicle_bus):
            self.vehicle.receive(msg, now)
        self.now_ns += CONTROL_PERIOD_NS

    def run(self, seconds: float, each: Callable[[LockstepHil], None] | None = None) -> None:
        for _ in range(int(round(seconds * 1e9 / CONTROL_PERIOD_NS))):
            self.step()
            if each is not None:
                each(self)

    def close(self) -> None:
        self.controller_bus.shutdown()
        self.vehicle_bus.shutdown()
