"""``interface:channel`` on the command line -> a python-can bus (python-can picks the backend by name).

    socketcan:can0          the vehicle (SocketCAN; 500 kbit/s is set when the link is brought up)
    socketcan:vcan0         a Linux host with vcan
    udp_multicast:239.74.163.2   two processes on one host without kernel CAN (inside a network namespace)
    virtual:name            in one process (tests)
"""

from __future__ import annotations

import can

from vehicle.runtime.echo_filter import EchoSuppressingBus

INTERFACES = ("socketcan", "udp_multicast", "virtual")


def parse_bus_spec(spec: str) -> tuple[str, str]:
    interface, sep, channel = spec.partition(":")
    if not sep or not channel:
        raise ValueError(f"bus {spec!r}: expected 'interface:channel', e.g. socketcan:can0 or udp_multicast:239.74.163.2")
    if interface not in INTERFACES:
        raise ValueError(f"bus {spec!r}: interface {interface!r} is not one of {', '.join(INTERFACES)}")
    return interface, channel


def receive_filters(frames) -> list[dict]:
    """python-can ``can_filters`` that pass exactly ``frames`` ((id, extended) pairs): on SocketCAN the kernel
    drops every other id before it reaches the process (error frames still arrive)."""
    return [{"can_id": i, "can_mask": 0x1FFFFFFF if ext else 0x7FF, "extended": ext} for i, ext in sorted(frames)]


def open_bus(interface: str, channel: str, bitrate: int = 500_000, receive: frozenset | None = None):
    """Open the bus; errors name the interface and channel. udp_multicast gets its own echoes removed.
    ``receive``: the (id, extended) frames to let through (``receive_filters``); None: every frame."""
    kwargs = {"bitrate": bitrate} if interface == "socketcan" else {}
    if receive is not None:
        kwargs["can_filters"] = receive_filters(receive)
    try:
        bus = can.Bus(interface=interface, channel=channel, **kwargs)
    except (can.CanError, OSError, ValueError, ImportError) as exc:
        raise ValueError(f"cannot open CAN bus {interface}:{channel}: {exc}") from None
    return EchoSuppressingBus(bus) if interface == "udp_multicast" else bus
