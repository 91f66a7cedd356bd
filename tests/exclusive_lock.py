"""Tests that run alone while the suite runs on several workers (pytest-xdist).

A test marked ``exclusive`` measures wall-clock timing (real-time factors, period errors, watchdog windows,
frames counted over a time window): a test beside it on another worker would make its figures the machine's
load, not the code's. Every test therefore runs under one lock file shared by the workers of a run: an
exclusive test holds it exclusively, every other test holds it shared, for the whole of its setup, call and
teardown (module and session fixtures included, which are made inside the first test that asks for them).

``exclusive(group="NAME")`` runs alone but for the other tests of its group: the user-mode Linux guests each
keep to one host CPU (a UML kernel is one process), so two guests run side by side on two cores, and no
other test beside them. The first of a group to enter takes the lock exclusively for the group and holds
an owner lock while it does; the others enter while the owner lock is held; the owner waits for the group's
last test before it lets go. Without xdist there is one process and no lock. Every lock is an ``flock``, so
a worker that dies lets go of what it held. With more than two workers an exclusive test may wait long
(flock does not favour a waiting exclusive lock); two workers never starve it.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

MARKER = "exclusive"


def run_folder() -> Path | None:
    """Where this xdist run's lock files are (its workers share ``PYTEST_XDIST_TESTRUNUID``); None outside xdist."""
    run_id = os.environ.get("PYTEST_XDIST_TESTRUNUID")
    if not run_id or "PYTEST_XDIST_WORKER" not in os.environ:
        return None
    folder = Path(tempfile.gettempdir()) / f"offroad-tests-{run_id}"
    folder.mkdir(exist_ok=True)
    return folder


@contextlib.contextmanager
def _flock(path: Path, mode: int) -> Iterator[object]:
    with open(path, "a") as f:
        fcntl.flock(f, mode)
        try:
            yield f
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


@contextlib.contextmanager
def held(exclusive: bool, group: str | None = None) -> Iterator[None]:
    """Holds the run's lock while the body runs: shared (an ordinary test), exclusive, or exclusive for a group."""
    folder = run_folder()
    if folder is None:
        yield
    elif group is None:
        with _flock(folder / "tests.lock", fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH):
            yield
    else:
        with _group_held(folder, group):
            yield


@contextlib.contextmanager
def _group_held(folder: Path, group: str) -> Iterator[None]:
    tests, owner = open(folder / "tests.lock", "a"), open(folder / f"{group}.owner", "a")
    members = open(folder / f"{group}.members", "a")
    owns = False
    try:
        with _flock(folder / "entry.lock", fcntl.LOCK_EX):  # one entrant at a time
            fcntl.flock(members, fcntl.LOCK_SH)  # counted in: the owner waits for every member
            try:  # the owner holds its file's lock exclusively while the group holds the tests
                fcntl.flock(owner, fcntl.LOCK_SH | fcntl.LOCK_NB)
                fcntl.flock(owner, fcntl.LOCK_UN)
                owned = False
            except BlockingIOError:
                owned = True
            if not owned:  # take the tests for the group (waits out the running tests)
                fcntl.flock(tests, fcntl.LOCK_EX)
                fcntl.flock(owner, fcntl.LOCK_EX)
                owns = True
        yield
    finally:
        fcntl.flock(members, fcntl.LOCK_UN)
        if owns:
            fcntl.flock(members, fcntl.LOCK_EX)  # the group's other members finish first
            fcntl.flock(owner, fcntl.LOCK_UN)
            fcntl.flock(tests, fcntl.LOCK_UN)
            fcntl.flock(members, fcntl.LOCK_UN)
        for f in (tests, owner, members):
            f.close()
