"""Tests that run alone while the suite runs on several workers (pytest-xdist).

A test marked ``exclusive`` measures wall-clock timing (real-time factors, period errors, watchdog windows,
timeouts in a guest kernel) or uses every core (a Ray cluster, DDP processes): a test beside it on the other
worker would make its figures the machine's load, not the code's. Every test therefore runs under one
lock file shared by the workers of a run: an exclusive test holds it exclusively, every other test holds it
shared, for the whole of its setup, call and teardown (module and session fixtures included, which are made
inside the first test that asks for them). Without xdist there is one process and no lock.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

MARKER = "exclusive"


def lock_path() -> Path | None:
    """The lock file of this xdist run (its workers share ``PYTEST_XDIST_TESTRUNUID``); None outside xdist."""
    run_id = os.environ.get("PYTEST_XDIST_TESTRUNUID")
    if not run_id or "PYTEST_XDIST_WORKER" not in os.environ:
        return None
    return Path(tempfile.gettempdir()) / f"offroad-tests-{run_id}.lock"


@contextlib.contextmanager
def held(exclusive: bool) -> Iterator[None]:
    """Holds the run's lock, exclusively or shared, while the body runs; nothing outside xdist."""
    path = lock_path()
    if path is None:
        yield
        return
    with open(path, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)
