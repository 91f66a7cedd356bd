"""A session fixture's files made once per test run, whatever the number of pytest-xdist workers.

Each xdist worker is a session of its own, so a session fixture is made once per worker; one that drives a
simulated collection (~75 s) would then cost each worker that time. ``made_once`` makes the files in a
folder beside the workers' own temporary folders, under a file lock: the first worker to ask makes them,
any other waits for it and reads the same files. Without xdist it is an ordinary temporary folder.
"""

from __future__ import annotations

import fcntl
import os
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest


def made_once(tmp_path_factory: pytest.TempPathFactory, name: str, make: Callable[[Path], None]) -> Path:
    """The folder ``name`` filled by ``make(folder)`` once in this run; a failed make is made again by the next."""
    if "PYTEST_XDIST_WORKER" not in os.environ:
        folder = tmp_path_factory.mktemp(name, numbered=True)
        make(folder)
        return folder
    shared = tmp_path_factory.getbasetemp().parent  # the run's folder, above each worker's own
    folder, done = shared / name, shared / f"{name}.done"
    with open(shared / f"{name}.lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            if not done.exists():
                if folder.exists():  # a make that failed part-way: start again
                    shutil.rmtree(folder)
                folder.mkdir()
                make(folder)
                done.touch()
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
    return folder
