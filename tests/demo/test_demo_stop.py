"""`offroad demo` ended by SIGTERM: the drive stops at the next cycle and its log is closed with a summary."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

from mcap.reader import make_reader

from foundation.mcap.log_scan import scan_log

REPO = Path(__file__).resolve().parents[2]
SEED = 5
STARTUP_DEADLINE_S = 25.0


def test_sigterm_closes_the_demo_log_with_its_summary(tmp_path):
    config = tmp_path / "small.toml"
    config.write_text(f"seed = {SEED}\n\n[terrain]\nextent_m = 100.0\n\n[lidar]\nazimuth_steps = 512\n")
    out = tmp_path / "logs"
    proc = subprocess.Popen([sys.executable, "-m", "offroad.main", "demo", "--scenario", "ramp", "--config", str(config),
                             "--planner", "route", "--max-time", "120", "--out", str(out), "--no-progress"],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + STARTUP_DEADLINE_S
        # a point cloud (64 × 512 × 13 B = 426 KB) fills a 256 KiB chunk of the runtime log by itself: a file
        # past 100 kB has committed chunks of the drive, not only its start
        while not any(f.stat().st_size > 100_000 for f in out.glob("*.mcap")):
            assert proc.poll() is None, proc.stderr.read()
            assert time.monotonic() < deadline, f"no log under {out} after {STARTUP_DEADLINE_S} s"
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 128 + signal.SIGTERM, stderr
    assert "stopped by SIGTERM" in stderr and "Traceback" not in stderr
    assert "ramp (route): goal NOT reached (stopped early)" in stdout
    (log,) = out.glob("demo_ramp_*_000.mcap")
    scan = scan_log(log)
    assert scan.has_summary and scan.truncated is None and scan.message_count > 0
    with open(log, "rb") as fh:
        assert make_reader(fh).get_summary().statistics.message_count == scan.message_count
    assert len(list(out.glob("demo_ramp_*.png"))) == 1  # the picture of the drive so far, beside the log
