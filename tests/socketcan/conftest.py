"""The SocketCAN tier: real ``socketcan`` sockets on vcan links, in a kernel that has them — a user-mode Linux
guest booted by tests/test_socketcan_guest.py (lab/vcan/uml_guest.py) or a Linux host with vcan. Collected only
where ``vcan0`` exists (tests/conftest.py); each test makes its own links with ``ip`` (root in the guest)."""

from __future__ import annotations

import itertools
import subprocess

import can
import pytest

_names = itertools.count()


@pytest.fixture
def vcan():
    """A fresh vcan link of this test's own (``vcanN``, up); deleted afterwards."""
    name = f"vcant{next(_names)}"
    subprocess.run(["ip", "link", "add", "dev", name, "type", "vcan"], check=True)
    subprocess.run(["ip", "link", "set", "up", name], check=True)
    yield name
    subprocess.run(["ip", "link", "del", name], check=False)


@pytest.fixture
def socketcan_bus():
    """Factory of socketcan buses; all are shut down afterwards."""
    buses: list[can.BusABC] = []

    def make(channel: str, **kwargs) -> can.BusABC:
        bus = can.Bus(interface="socketcan", channel=channel, **kwargs)
        buses.append(bus)
        return bus

    yield make
    for bus in buses:
        bus.shutdown()
