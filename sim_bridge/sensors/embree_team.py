"""Processes that cast one batch of rays on the same Embree scene together, one per core.

embreex casts ray by ray in a loop that holds the GIL, so one process casts on one core (about
15 ms of a 64 × 1024 scan's 19 ms on one core of the 2-core host). Helpers forked after the scene is committed share the scene's memory
(copy-on-write, and casting never writes it). The caller writes the batch into ``rows``, memory all
of them map (an anonymous shared mapping made before the forks), and sends its size over a pipe to
each helper; then every member, the caller too, takes chunks of ``CHUNK`` rays off a shared counter
(under a lock) and casts them in place until none is left, and the helpers answer. Taking chunks
rather than fixed shares keeps a member that the host's other work delays from holding up the rest:
it casts fewer chunks. Each ray is cast alone, so who casts it changes no result.

A helper is a bare ``os.fork``: it runs only the loop below and leaves by ``os._exit``, so none of
its parent's exit handlers, stream flushes or locks (another thread may have held one at the fork)
are touched in it. It keeps only its end of the pipe: every other inherited descriptor (sockets,
files, the other helpers' pipes) is closed before its first answer, which the constructor waits
for, so from then on it holds no port or file of its parent open. It exits when told, or when its
parent's end of the pipe closes (the parent exited or died).
"""

from __future__ import annotations

import mmap
import multiprocessing
import os
import signal
import time
import weakref

import numpy as np

CAPACITY = 1 << 16  # rays per batch
CHUNK = 2048  # rays per chunk: about 0.5 ms of casting, against a few µs to take it
ANSWER_TIMEOUT_S = 30.0
_ROWS = 7  # start xyz, direction xyz, reach (in) / distance (out)


class EmbreeTeam:
    """This process and ``helpers`` forked ones casting on ``scene`` (an embreex ``EmbreeScene``)."""

    def __init__(self, scene, helpers: int):
        self._scene = scene
        self._memory = mmap.mmap(-1, _ROWS * CAPACITY * 4 + 8)  # anonymous and shared: the helpers map it too
        self.rows = np.ndarray((_ROWS, CAPACITY), dtype=np.float32, buffer=self._memory)
        self._next = np.ndarray((1,), dtype=np.int64, buffer=self._memory, offset=_ROWS * CAPACITY * 4)
        self._lock = multiprocessing.Lock()
        self.owner = os.getpid()  # a process forked from the owner later must not use (or stop) these helpers
        self._conns, self.pids, self._exited = [], [], []
        self._finalizer = weakref.finalize(self, _stop, self._conns, self.pids, self._exited, self.owner)
        for _ in range(helpers):
            self._fork_helper()

    def cast(self, count: int) -> None:
        """Cast rays 0 … count − 1 of ``rows`` (starts and directions in the scene's frame, reaches):
        each reach in ``rows[6]`` becomes the hit's distance, or stays where the ray missed."""
        self._next[0] = 0
        for conn in self._conns:
            conn.send(count)
        _take_chunks(self._scene, self.rows, count, self._next, self._lock, CHUNK if self._conns else count)
        for pid, conn in zip(self.pids, self._conns):
            _answer(conn, pid)

    @property
    def alive(self) -> bool:
        """Whether every helper still runs."""
        return not any(_reaped(pid, self._exited) for pid in self.pids)

    def close(self) -> None:
        """Stop the helpers (also done when this object is collected, or at exit)."""
        self._finalizer()

    def _fork_helper(self) -> None:
        conn, child_end = multiprocessing.Pipe()
        pid = os.fork()
        if pid == 0:  # the helper
            code = 1
            try:
                _serve(self._scene, child_end, self.rows, self._next, self._lock)
                code = 0
            finally:
                os._exit(code)
        child_end.close()
        self._conns.append(conn)
        self.pids.append(pid)
        _answer(conn, pid)  # its first answer: it holds none of this process's descriptors any more


def _take_chunks(scene, rows: np.ndarray, count: int, next_chunk: np.ndarray, lock, chunk: int) -> None:
    """Cast chunks of ``rows`` off the shared counter until none is left."""
    chunks = -(-count // chunk) if count else 0
    while True:
        with lock:
            i = int(next_chunk[0])
            next_chunk[0] = i + 1
        if i >= chunks:
            return
        a, b = i * chunk, min(count, (i + 1) * chunk)
        scene.run(rows[0:3, a:b].T, rows[3:6, a:b].T, dists=rows[6, a:b], query="DISTANCE")


def _serve(scene, conn, rows: np.ndarray, next_chunk: np.ndarray, lock) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C stops the parent, whose exit ends this loop
    keep = conn.fileno()
    os.closerange(3, keep)
    os.closerange(keep + 1, os.sysconf("SC_OPEN_MAX"))
    conn.send(0)
    while True:
        try:
            count = conn.recv()
        except EOFError:  # the parent is gone
            return
        if count is None:
            return
        _take_chunks(scene, rows, count, next_chunk, lock, CHUNK)
        conn.send(count)


def _answer(conn, pid: int) -> None:
    if not conn.poll(ANSWER_TIMEOUT_S):
        raise RuntimeError(f"the Embree helper process (pid {pid}) did not answer in {ANSWER_TIMEOUT_S} s")
    try:
        conn.recv()
    except EOFError:
        raise RuntimeError(f"the Embree helper process (pid {pid}) exited") from None


def _reaped(pid: int, exited: list) -> bool:
    """Whether helper ``pid`` has exited (and is reaped), without waiting."""
    if pid not in exited:
        try:
            if os.waitpid(pid, os.WNOHANG) != (0, 0):
                exited.append(pid)
        except ChildProcessError:
            exited.append(pid)
    return pid in exited


def _stop(conns: list, pids: list, exited: list, owner: int) -> None:
    if os.getpid() != owner:  # a copy inherited by a later fork: the helpers are its owner's
        return
    for conn in conns:
        try:
            conn.send(None)
        except OSError:
            pass
        conn.close()
    deadline, killed = time.monotonic() + 2.0, False
    while not all([_reaped(pid, exited) for pid in pids]):
        if not killed and time.monotonic() > deadline:
            for pid in pids:
                if not _reaped(pid, exited):
                    os.kill(pid, signal.SIGKILL)  # it did not stop when told
            killed = True
        time.sleep(0.002)
