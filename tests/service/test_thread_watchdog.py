"""The watchdog vouches for every critical thread (vehicle/service/notifier.py ``watch``): the pings stop, and
STATUS names the thread, once one has made no progress within its deadline — a thread that died or is stuck —
and resume when it does again; a real CAN receive thread that dies stops them; and `offroad run` watches its
receive, planner and log-writer threads without a false stall. Against a real notify socket (AF_UNIX
datagrams, as systemd listens)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import can
import pytest

from vehicle.can_io.receiver import CanReceiveThread
from vehicle.service.notifier import ServiceConfig, ServiceNotifier

pytestmark = pytest.mark.exclusive  # run alone (tests/exclusive_lock.py): thread deadlines of the running controller against the clock

OFFROAD = str(Path(sys.executable).with_name("offroad"))


def _drain(sock, seconds: float) -> list[str]:
    out, end = [], time.monotonic() + seconds
    while (left := end - time.monotonic()) > 0:
        sock.settimeout(left)
        try:
            out.append(sock.recv(4096).decode())
        except TimeoutError:
            break
    return out


class _Collector:
    """Reads the notify socket on a thread, as systemd does: a datagram socket nobody reads blocks its
    sender after a few messages (max_dgram_qlen)."""

    def __init__(self, sock):
        self.sock, self.got, self._done = sock, [], threading.Event()
        self._thread = threading.Thread(target=self._read, daemon=True)

    def _read(self) -> None:
        while not self._done.is_set():
            self.got.extend(_drain(self.sock, 0.2))

    def __enter__(self) -> list[str]:
        self._thread.start()
        return self.got

    def __exit__(self, *exc) -> None:
        self._done.set()
        self._thread.join(timeout=5)


def test_a_thread_past_its_deadline_stops_the_pings_naming_it_and_its_progress_resumes_them(notify_socket):
    clock = [10_000_000_000]
    n = ServiceNotifier(stall_limit_ns=500_000_000, clock_ns=lambda: clock[0])
    planner = [None]  # the planner's last progress; None: none yet, counted from watch()
    n.watch("planner", lambda: planner[0], 2_000_000_000)
    n.loop_alive(11_000_000_000)
    assert n.tick(11_000_000_000) is True  # the planner 1 s since watch: within its 2 s
    assert n.tick(12_000_000_001) is False  # 2 s + 1 ns without a first turn: stalled (the loop's 1 s is too)
    planner[0] = 12_100_000_000
    n.loop_alive(12_100_000_000)
    assert n.tick(12_200_000_000) is True and n.stalled_threads == ()
    n.loop_alive(14_300_000_000)  # the loop goes on; the planner's last turn was at 12.1 s
    assert n.tick(14_300_000_000) is False and n.stalled_threads == ("planner",)
    got = _drain(notify_socket, 0.1)
    assert got[:2] == ["WATCHDOG=1", "STATUS=control loop stalled: no cycle for 1.00 s; planner thread silent for "
                                     "2.00 s (deadline 2.00 s); watchdog pings stopped"]
    assert got[-1] == "STATUS=planner thread silent for 2.20 s (deadline 2.00 s); watchdog pings stopped"
    assert n.stalls == 2 and n.pings_sent == 2


class _DyingBus(can.BusABC):
    """A virtual bus whose receive fails with a bug's exception after ``after`` calls: the thread dies of it."""

    def __init__(self, after: int):
        self._bus = can.Bus(interface="virtual", channel="dying-receiver")
        self._left = after
        super().__init__(channel="dying-receiver")

    def _recv_internal(self, timeout):
        self._left -= 1
        if self._left < 0:
            raise RuntimeError("a bug in the receive path")
        return self._bus._recv_internal(timeout)

    def send(self, msg, timeout=None):
        self._bus.send(msg, timeout)

    def shutdown(self):
        self._bus.shutdown()
        super().shutdown()


def test_a_receive_thread_that_died_stops_the_pings(notify_socket, monkeypatch):
    monkeypatch.setattr("threading.excepthook", lambda args: None)  # the thread's death is the point here
    n = ServiceNotifier(stall_limit_ns=500_000_000)
    bus = _DyingBus(after=10)  # ~10 turns of 50 ms, then the exception
    with _Collector(notify_socket) as got, CanReceiveThread(bus) as receiver:
        n.watch("can-receive", lambda: receiver.progress_ns, 300_000_000)
        n.ready()
        t0 = time.monotonic()
        while time.monotonic() - t0 < 2.0:  # the loop keeps cycling: only the receive thread is gone
            n.loop_alive(time.monotonic_ns())
            time.sleep(0.01)
        assert not receiver._thread.is_alive()
        n.close()
    # alive ~0.5 s (10 turns × 50 ms), then its 0.3 s deadline + ≤ 0.1 s interval: ≤ ~9 of the 20 pings in 2 s
    assert 1 <= got.count("WATCHDOG=1") == n.pings_sent <= 12, got
    assert n.stalled_threads == ("can-receive",) and n.stalls == 1
    status = [m for m in got if m.startswith("STATUS=")]
    assert len(status) == 1 and status[0].startswith("STATUS=can-receive thread silent for ")
    assert status[0].endswith("s (deadline 0.30 s); watchdog pings stopped")
    bus.shutdown()


def test_deadlines_come_from_the_service_section():
    svc = ServiceConfig(receive_stall_s=0.25, planner_stall_s=3.0, log_writer_stall_s=7.5)
    assert (svc.deadline_ns("can-receive"), svc.deadline_ns("planner"), svc.deadline_ns("log-writer")) == (
        250_000_000, 3_000_000_000, 7_500_000_000)


def test_offroad_run_watches_its_threads_without_a_false_stall(tmp_path, notify_socket):
    route = tmp_path / "route.csv"
    route.write_text("lat,lon\n50.0,8.0\n50.001,8.0\n")
    cfg = tmp_path / "run.toml"
    cfg.write_text(f'[can]\ninterface = "virtual"\nchannel = "watchdog-run"\n[route]\nfile = "{route}"\n'
                   f'[log]\ndirectory = "{tmp_path / "logs"}"\n[planner]\nkind = "route"\n')
    with _Collector(notify_socket) as got:
        r = subprocess.run([OFFROAD, "run", "--config", str(cfg), "--duration", "3", "--summary",
                            str(tmp_path / "s.json")], capture_output=True, text=True, timeout=120,
                           env=dict(os.environ))
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "s.json").read_text())
    assert s["watchdog"]["watched"] == ["control", "can-receive", "log-writer", "planner"]
    # 3 s at one ping per 100 ms: ~30; no thread ever past its deadline
    assert s["watchdog"]["stalls"] == 0 and s["watchdog"]["pings"] >= 15, s["watchdog"]
    assert got.count("WATCHDOG=1") == s["watchdog"]["pings"] and got[0] == "READY=1"
