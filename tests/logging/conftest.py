"""A log file left by a writer killed with SIGKILL (shared by the kill-safety and CLI tests)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
MIN_WRITTEN = 3000  # ≈ 20 chunks: a CAN frame record is ~190 B uncompressed, a chunk 4096 B → ~21 frames/chunk


@dataclass(frozen=True)
class KilledLog:
    path: Path
    written_before_kill: int   # the writer's last report: messages in chunks it had committed


@pytest.fixture(scope="session")
def killed_log(tmp_path_factory) -> KilledLog:
    directory = tmp_path_factory.mktemp("killed")
    proc = subprocess.Popen([sys.executable, "-m", "tests.logging.writer_process", str(directory)],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    written = 0
    deadline = time.monotonic() + 20.0
    try:
        for line in proc.stdout:
            written = int(line.split()[1])
            if written >= MIN_WRITTEN or time.monotonic() > deadline:
                break
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read()
    assert written >= MIN_WRITTEN, f"writer reported only {written} messages: {proc.stderr.read()}"
    files = sorted(directory.glob("killed_*_000.mcap"))
    assert len(files) == 1
    return KilledLog(files[0], written)
