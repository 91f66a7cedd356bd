"""`offroad run --live`: a real controller process (python-can virtual bus, its 100 Hz loop, the runtime log)
serves its log's channels over the Foxglove WebSocket protocol, and a real client (lab/viewer/live_client.py)
receives them — every message it receives is, byte for byte and at the same log time, one the log file holds."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from lab.viewer.live_client import BackgroundWatcher

REPO = Path(__file__).resolve().parents[2]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _config(tmp_path: Path, port: int) -> Path:
    route = tmp_path / "route.csv"
    route.write_text("lat,lon\n36.0,-115.0\n36.0005,-115.0\n")  # ~55 m north
    f = tmp_path / "run.toml"
    f.write_text(f'[can]\ninterface = "virtual"\nchannel = "live-test"\n[route]\nfile = "{route}"\n'
                 f'[log]\ndirectory = "{tmp_path / "logs"}"\n[live]\nport = {port}\n')
    return f


@pytest.mark.exclusive  # run alone (tests/exclusive_lock.py): frames sent at 100 Hz counted over a wall-clock window
def test_a_client_of_a_running_controller_receives_what_its_log_records(tmp_path):
    port = _free_port()
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "offroad.main", "run", "--config", str(_config(tmp_path, port)),
                             "--duration", "12", "--live"], cwd=REPO, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + 60
        line = ""
        while "live view at" not in line:  # the server is up before the bus opens
            line = proc.stdout.readline()
            assert line or proc.poll() is None, "offroad run exited before serving"
            assert time.monotonic() < deadline, "no live view within 60 s"
        assert f"ws://127.0.0.1:{port}" in line
        watcher = BackgroundWatcher(f"ws://127.0.0.1:{port}", seconds=60)
        time.sleep(4.0)  # 4 s of the running loop watched
        got = watcher.stop()
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out
    logs = sorted((tmp_path / "logs").glob("*.mcap"))
    assert logs
    in_file: dict[tuple[str, int], list[bytes]] = {}  # several messages may share a log time (one cycle's frames)
    for path in logs:
        with open(path, "rb") as f:
            for _, channel, message in make_reader(f).iter_messages():
                in_file.setdefault((channel.topic, message.log_time), []).append(message.data)
    received = [((topic, t), data) for topic, msgs in got.messages.items() for t, data in msgs]
    # the CAN frames the controller sends (its 100 Hz command, 20 Hz heartbeat) served at [live]'s default
    # 25 Hz: ≥ 3 s × 25 × 0.9 = 67 in the ~4 s watched (a loaded host may stall the client's first second),
    # never two within 40 ms of log time
    tx = sorted(t for (topic, t), _ in received if topic == "/can/tx")
    assert len(tx) >= 67, len(tx)
    assert min(b - a for a, b in zip(tx, tx[1:])) >= 40_000_000
    assert len({topic for (topic, _), _ in received}) >= 3, sorted({topic for (topic, _), _ in received})
    missing = [k for k, data in received if data not in in_file.get(k, [])]
    assert not missing, missing[:5]  # everything served live is in the file, byte for byte, at its log time
    advertised = {c["topic"]: c for c in got.channels.values()}
    assert advertised["/can/tx"]["encoding"] == "json"


def _served_and_recorded(proc, port, watch_s, log_dir, exit_status=0):
    deadline = time.monotonic() + 120
    line = ""
    while "live view at" not in line:
        line = proc.stdout.readline()
        assert line or proc.poll() is None, "exited before serving"
        assert time.monotonic() < deadline, "no live view within 120 s"
    watcher = BackgroundWatcher(f"ws://127.0.0.1:{port}", seconds=watch_s)
    out, _ = proc.communicate(timeout=watch_s)  # watched to the end of the run: the server closes with it
    got = watcher.stop()
    assert proc.returncode == exit_status, out
    in_file: dict[tuple[str, int], list[bytes]] = {}
    for path in sorted(Path(log_dir).glob("*.mcap")):
        with open(path, "rb") as f:
            for _, channel, message in make_reader(f).iter_messages():
                in_file.setdefault((channel.topic, message.log_time), []).append(message.data)
    return got, in_file


def test_a_client_of_the_demo_sees_the_drive_in_3d(tmp_path):
    """`offroad demo --live`: the channels Foxglove's 3D panel draws (docs/foxglove.md) arrive while it drives."""
    port = _free_port()
    config = tmp_path / "sim.toml"
    config.write_text(f"[lidar]\nazimuth_steps = 256\n[live]\nport = {port}\n")  # a coarse scan: a short test
    proc = subprocess.Popen([sys.executable, "-m", "offroad.main", "demo", "--scenario", "base", "--max-time", "6",
                             "--config", str(config), "--out", str(tmp_path / "logs"), "--no-progress", "--live"],
                            cwd=REPO, env=dict(os.environ, PYTHONUNBUFFERED="1"), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        # 6 s is short of the goal: exit status 1 ("goal NOT reached"), the drive itself without a stop
        got, in_file = _served_and_recorded(proc, port, 300, tmp_path / "logs", exit_status=1)
    finally:
        if proc.poll() is None:
            proc.kill()
    received = [((topic, t), data) for topic, msgs in got.messages.items() for t, data in msgs]
    topics = {topic for (topic, _), _ in received}
    for wanted in ("/tf", "/tf_static", "/lidar/points", "/perception/maps", "/planning/candidates",
                   "/planning/plan_scene", "/safety/state", "/can/tx"):
        assert wanted in topics, (wanted, sorted(topics))
    assert not [k for k, data in received if data not in in_file.get(k, [])]  # each one the file's, byte for byte
