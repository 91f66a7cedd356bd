"""Fixtures: the packaged DBC and in-process python-can ``virtual`` buses (the CI kernel has no AF_CAN)."""

from __future__ import annotations

import can
import pytest

from can_dbc.database import load_database


@pytest.fixture(scope="module")
def db():
    return load_database()


@pytest.fixture
def virtual_bus(request):
    """Factory of virtual buses on a channel private to this test; all are shut down afterwards."""
    channel = f"tests-can:{request.node.nodeid}"
    buses: list[can.BusABC] = []

    def make(**kwargs) -> can.BusABC:
        bus = can.Bus(interface="virtual", channel=channel, **kwargs)
        buses.append(bus)
        return bus

    yield make
    for bus in buses:
        bus.shutdown()
