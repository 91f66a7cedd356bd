"""`offroad sim` killed mid-run: SIGKILL leaves a file read up to its last complete chunk, SIGTERM and
SIGINT a complete one (summary and footer). The simulator runs as a real process, killed by a real signal."""

from __future__ import annotations

import io
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from foundation.mcap.log_scan import NS_PER_S, scan_log
from foundation.mcap.recorder import McapRecorder

REPO = Path(__file__).resolve().parents[2]
SEED = 7  # the simulation's (--seed) and the moment of the kill's
# Every commit of the recorder ends in a 38-byte provisional trailer; before the first chunk the file holds
# the header and the scenario metadata (< 1 KiB). The first chunk is 4 MiB uncompressed (a 64 × 512 scan
# alone is 426 KB): a file of 1 MB or more has at least one complete chunk in it.
ONE_CHUNK_BYTES = 1_000_000
MAX_EXTRA_S = 2.0  # then up to this much longer (seeded), so the kill falls anywhere in a chunk's cycle (~0.4 s)
STARTUP_DEADLINE_S = 20.0
CUT_SHORT = ("complete without summary", "truncated")  # what `offroad log info` says of a killed writer's file


def _start_sim(tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    config = tmp_path / "small.toml"
    config.write_text("[terrain]\nextent_m = 100.0\n\n[lidar]\nazimuth_steps = 512\n")
    out = tmp_path / "run.mcap"
    proc = subprocess.Popen([sys.executable, "-m", "offroad.main", "sim", "--scenario", "ramp", "--duration", "60",
                             "--seed", str(SEED), "--config", str(config), "--out", str(out), "--no-progress"],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return proc, out


def _wait_for_a_chunk(proc: subprocess.Popen, out: Path) -> int:
    deadline = time.monotonic() + STARTUP_DEADLINE_S
    while time.monotonic() < deadline:
        size = out.stat().st_size if out.exists() else 0
        if size >= ONE_CHUNK_BYTES:
            return size
        if proc.poll() is not None:
            pytest.fail(f"offroad sim ended early ({proc.returncode}): {proc.stderr.read()}")
        time.sleep(0.05)
    proc.kill()
    proc.wait()
    pytest.fail(f"{out} did not reach {ONE_CHUNK_BYTES} bytes in {STARTUP_DEADLINE_S} s")


def _log_info(path: Path) -> str:
    done = subprocess.run([sys.executable, "-m", "offroad.main", "log", "info", str(path)], cwd=REPO,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    return done.stdout


def _field(info: str, name: str) -> str:
    return next(line.split(":", 1)[1].strip() for line in info.splitlines() if line.startswith(f"{name}:"))


def _span_s(scan) -> float:
    return (scan.end_ns - scan.start_ns) / NS_PER_S


def test_sigkill_leaves_a_file_read_up_to_its_last_complete_chunk(tmp_path):
    proc, out = _start_sim(tmp_path)
    try:
        _wait_for_a_chunk(proc, out)
        time.sleep(random.Random(SEED).uniform(0.0, MAX_EXTRA_S))
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    info = _log_info(out)
    assert int(_field(info, "messages")) >= 1
    assert _field(info, "state").startswith(CUT_SHORT), info  # cut short: no summary, or a write cut mid-way
    scan = scan_log(out)
    assert scan.message_count == int(_field(info, "messages")) and not scan.has_summary
    # Each 10 ms step writes /ground_truth/pose first and then the other channels (physics steps of 5 ms;
    # nothing is due at the odd ones), so a file read to log time T after the start holds the poses at
    # 0, 10 ms, …, T: 100 × T + 1 of them; a chunk boundary inside the last step leaves /imu one short at most.
    poses = scan.channels["/ground_truth/pose"].count
    assert poses == round(100 * _span_s(scan)) + 1
    assert poses - 1 <= scan.channels["/imu"].count <= poses
    assert scan.channels["/route"].count == 1 and scan.channels["/ground_truth/terrain"].count == 1
    if scan.truncated is None:  # the kill fell between two commits: the file ends in a valid footer, so the
        with open(out, "rb") as fh:  # seeking reader (Foxglove's kind) opens it too and reads it linearly
            reader = make_reader(fh)
            assert reader.get_summary() is None
            assert sum(1 for _ in reader.iter_messages(log_time_order=False)) == scan.message_count


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_sigterm_and_sigint_finish_the_file(tmp_path, sig):
    proc, out = _start_sim(tmp_path)
    try:
        _wait_for_a_chunk(proc, out)
        proc.send_signal(sig)
        _, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 128 + sig, stderr  # SIGTERM: 143, SIGINT: 130
    assert f"stopped by {signal.Signals(sig).name}" in stderr and "Traceback" not in stderr
    info = _log_info(out)
    assert _field(info, "state") == "complete (closed by its writer, with summary)"
    scan = scan_log(out)
    with open(out, "rb") as fh:
        summary = make_reader(fh).get_summary()
    assert summary is not None and summary.statistics.message_count == scan.message_count
    # the loop stops between two steps, so every 10 ms step is whole: 100 × T + 1 poses and as many IMU samples
    poses = scan.channels["/ground_truth/pose"].count
    assert poses == round(100 * _span_s(scan)) + 1 == scan.channels["/imu"].count
    # …and a scan at 0, 100 ms, …: ⌊10 × T⌋ + 1 of them
    assert scan.channels["/lidar/points"].count == int(10 * _span_s(scan) + 1e-9) + 1


def test_a_copy_of_a_recorder_file_at_any_moment_is_a_valid_mcap(tmp_path):
    """What a kill between two writes leaves, without the process: after every message the bytes on disk
    are a valid MCAP holding every message of every finished chunk (at most one chunk behind)."""
    path = tmp_path / "rec.mcap"
    rec = McapRecorder(path, chunk_size=1024)  # a new file, created exclusively (as `offroad sim --out` a new name)
    assert _messages_in(path.read_bytes()) == 0  # the header alone, already a valid (empty) file
    behind = []
    for i in range(300):
        rec.write_json("/t", "T", {"type": "object"}, {"i": i, "pad": "x" * 40}, 1_000 + i)
        behind.append(i + 1 - _messages_in(path.read_bytes()))
    rec.close()
    # a message is ~80 B in its chunk, a chunk closes past 1024 B: at most ~14 messages wait in the open one
    assert max(behind) <= 16 and min(behind) == 0
    assert _messages_in(path.read_bytes()) == 300 and scan_log(path).has_summary
    with pytest.raises(FileExistsError):  # never written over: a command that replaces a file renames a new one
        McapRecorder(path)
    assert _messages_in(path.read_bytes()) == 300


def _messages_in(data: bytes) -> int:
    reader = make_reader(io.BytesIO(data))
    assert data.startswith(b"\x89MCAP0\r\n")
    return sum(1 for _ in reader.iter_messages(log_time_order=False))
