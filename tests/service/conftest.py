"""A real notify socket for the watchdog's tests: AF_UNIX datagrams, bound where NOTIFY_SOCKET says, as
systemd listens; WATCHDOG_USEC 200 ms, so the pings go every 100 ms."""

from __future__ import annotations

import socket

import pytest

WATCHDOG_USEC = 200_000  # → pings every 100 ms


@pytest.fixture
def notify_socket(tmp_path, monkeypatch):
    path = tmp_path / "notify.sock"
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(str(path))
    monkeypatch.setenv("NOTIFY_SOCKET", str(path))
    monkeypatch.setenv("WATCHDOG_USEC", str(WATCHDOG_USEC))
    monkeypatch.delenv("WATCHDOG_PID", raising=False)
    yield sock
    sock.close()
