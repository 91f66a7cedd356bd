"""ServiceNotifier against a real notify socket (AF_UNIX datagrams, as systemd listens)."""

from __future__ import annotations

import socket
import threading
import time

import pytest

from vehicle.service.notifier import ServiceNotifier

INTERVAL_S = 0.1
STALL_NS = 300_000_000       # 0.3 s
SLACK_S = 0.15               # thread wake-up and scheduling on a loaded 2-core machine


def _drain(sock, seconds: float) -> list[tuple[float, str]]:
    """Datagrams received during ``seconds``, with their arrival time (monotonic s)."""
    out = []
    end = time.monotonic() + seconds
    while (left := end - time.monotonic()) > 0:
        sock.settimeout(left)
        try:
            data = sock.recv(4096)
        except socket.timeout:
            break
        out.append((time.monotonic(), data.decode()))
    return out


def test_ready_status_and_stopping_arrive(notify_socket):
    n = ServiceNotifier(stall_limit_ns=STALL_NS)
    assert n.enabled and n.watchdog_interval_ns == 100_000_000  # 200 000 µs / 2
    n.ready()
    n.status("driving\nroute 3")
    n.stopping()
    n.close()
    got = [text for _, text in _drain(notify_socket, 0.2)]
    # no loop_alive yet: the watchdog thread sent nothing
    assert got == ["READY=1", "STATUS=driving route 3", "STOPPING=1"]


def test_pings_follow_the_loop_stop_on_a_stall_and_resume(notify_socket):
    n = ServiceNotifier(stall_limit_ns=STALL_NS)
    running = threading.Event()
    last_alive = [0.0]

    def loop():
        while True:
            running.wait()
            n.loop_alive(time.monotonic_ns())
            last_alive[0] = time.monotonic()
            time.sleep(0.01)  # 100 Hz

    threading.Thread(target=loop, daemon=True).start()
    running.set()
    n.ready()
    alive = [t for t, s in _drain(notify_socket, 0.6) if s == "WATCHDOG=1"]
    assert len(alive) >= 3  # 0.6 s at one ping per 0.1 s → ~6 (at least half of them, loaded machine)

    running.clear()
    time.sleep(0.02)
    stopped_at = last_alive[0]
    after = _drain(notify_socket, 1.2)
    window_end = time.monotonic()
    pings = [t for t, s in after if s == "WATCHDOG=1"]
    # pings may go on while the last cycle is ≤ 0.3 s old, then at most one interval later they stop
    assert all(t - stopped_at <= STALL_NS / 1e9 + INTERVAL_S + SLACK_S for t in pings)
    assert any(s.startswith("STATUS=control loop stalled") for _, s in after)
    # and stay stopped: ≥ 0.4 s (4 intervals) of silence to the end of the window
    assert window_end - (pings[-1] if pings else stopped_at) > 0.4
    assert n.stalls == 1

    running.set()
    resumed = _drain(notify_socket, 0.5)
    assert sum(s == "WATCHDOG=1" for _, s in resumed) >= 2  # ~5 in 0.5 s
    n.close()
    assert _drain(notify_socket, 0.25) == []  # closed: no more pings


def test_tick_decides_from_the_age_of_the_last_cycle(notify_socket):
    """The watchdog decision itself, with explicit times (no thread: ready() is not called)."""
    n = ServiceNotifier(stall_limit_ns=STALL_NS)
    assert n.tick(1_000_000_000) is False                 # no cycle seen yet
    n.loop_alive(1_000_000_000)
    assert n.tick(1_300_000_000) is True                  # 0.3 s old: at the limit, still alive
    assert n.tick(1_300_000_001) is False                 # 1 ns past the limit: stalled
    n.loop_alive(1_400_000_000)
    assert n.tick(1_450_000_000) is True                  # recovered
    got = [s for _, s in _drain(notify_socket, 0.1)]
    assert got == ["WATCHDOG=1", "STATUS=control loop stalled: no cycle for 0.30 s; watchdog pings stopped",
                   "STATUS=control loop running again", "WATCHDOG=1"]
    assert n.pings_sent == 2 and n.stalls == 1


def test_without_notify_socket_everything_is_a_safe_no_op(monkeypatch):
    monkeypatch.delenv("NOTIFY_SOCKET", raising=False)
    monkeypatch.delenv("WATCHDOG_USEC", raising=False)
    n = ServiceNotifier()
    assert not n.enabled and n.watchdog_interval_ns is None
    n.ready()
    n.status("x")
    n.loop_alive(1)
    assert n.tick(2) is False and n.pings_sent == 0 and n.send_errors == 0
    n.stopping()
    n.close()


def test_a_vanished_socket_is_counted_not_raised(notify_socket, tmp_path):
    n = ServiceNotifier(stall_limit_ns=STALL_NS)
    notify_socket.close()
    (tmp_path / "notify.sock").unlink()
    n.status("x")
    assert n.send_errors == 1 and "STATUS" in n.last_error


def test_watchdog_of_another_process_is_not_ours(notify_socket, monkeypatch):
    monkeypatch.setenv("WATCHDOG_PID", "1")
    assert ServiceNotifier(stall_limit_ns=STALL_NS).watchdog_interval_ns is None


@pytest.mark.parametrize("usec, message", [
    ("abc", "WATCHDOG_USEC='abc': expected a positive integer"),
    ("0", "WATCHDOG_USEC='0': expected a positive integer"),
])
def test_unusable_watchdog_settings_refuse_to_start(notify_socket, monkeypatch, usec, message):
    monkeypatch.setenv("WATCHDOG_USEC", usec)
    with pytest.raises(ValueError, match=message):
        ServiceNotifier(stall_limit_ns=STALL_NS)


def test_stall_limit_must_be_positive_integer_ns(notify_socket):
    with pytest.raises(ValueError, match="stall_limit_ns must be a positive integer, got 0.5"):
        ServiceNotifier(stall_limit_ns=0.5)
