"""``frame_sender(bus)``: the simulated vehicle's frames out, one system call each where the bus is SocketCAN.

python-can's ``SocketcanBus.send`` reads the wall clock, looks up a child logger (a module lock), asks
``select()`` whether the socket is writable and then writes: three system calls and a lock a frame. Where a
system call is cheap that is nothing; in the user-mode Linux guest the SocketCAN tier runs in, every system
call traps to the host, clock reads included (no vDSO): 59 µs each against 0.05–0.25 µs on the host, and
the vehicle's 360 frames a second spent ~60 % of the simulator's CPU in that path (py-spy in the guest,
2026-12-25), the one CPU the controller under test shares.

On a ``SocketcanBus`` the frame is python-can's own encoding (``build_can_frame``, classic and FD alike)
written with ``MSG_DONTWAIT``: the same never-wait semantics as python-can's select-then-write with no
timeout (a full transmit queue fails the frame instead of blocking the cycle), in one call. The errors are
python-can's: ``can.CanOperationError`` naming the cause (``ENETDOWN`` with the link down, ``ENOBUFS``
with the queue full). Any other bus (virtual, udp_multicast) sends through ``bus.send``.
"""

from __future__ import annotations

import socket
from collections.abc import Callable

import can

try:  # SocketCAN exists on Linux only; elsewhere no bus is a SocketcanBus
    from can.interfaces.socketcan.socketcan import SocketcanBus, build_can_frame
except ImportError:  # pragma: no cover - not Linux
    SocketcanBus = None


def frame_sender(bus: can.BusABC) -> Callable[[can.Message], None]:
    """A function that sends one frame on ``bus`` or raises ``can.CanError`` (see the module docstring)."""
    if SocketcanBus is None or not isinstance(bus, SocketcanBus) or not bus.channel:
        return bus.send  # python-can's own path; an unbound SocketCAN socket needs sendto per frame
    sock = bus.socket

    def send(msg: can.Message) -> None:
        try:
            sock.send(build_can_frame(msg), socket.MSG_DONTWAIT)
        except OSError as error:  # as SocketcanBus._send_once words it
            raise can.CanOperationError(f"Failed to transmit: {error.strerror}", error.errno) from error

    return send
