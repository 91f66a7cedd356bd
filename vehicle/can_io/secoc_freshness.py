"""The SecOC receiver's freshness kept across restarts (``[can] secoc_freshness_file``, can_dbc/secoc.py).

Without it a receiver started again knows no last value, synchronises on any value the key signed, and so
accepts, once, a frame recorded before the restart. Here the last accepted full freshness value of each
authenticated message is written to a state file, and a receiver started again resumes from it plus a margin:

- **Written** by a thread of its own (never the 100 Hz loop's): every ``write_period_s`` where a value
  changed, and once more at a clean stop (``close``). Each write is whole or absent: a temporary name, fsync,
  rename over the file, fsync of the directory (foundation/output_file.py). A write that fails is counted and
  named (``last_error``), and tried again at the next period; the loop is never stopped by it.
- **Resumed** at start: ``resume_from_file`` sets each message's last accepted value to the file's + ``margin``.
  Between two writes the receiver may accept more values, which a kill leaves out of the file; the margin
  must exceed them, so ``required_margin`` asks for at least the frames a message's cycle time allows in two
  write periods (one period, and one write in flight): ⌈2 × period / cycle⌉. ESTOP every 50 ms with writes
  every 1 s: 40. The price is paid by the genuine sender after a restart quicker than margin × cycle: its
  frames up to the file's value + margin are refused (64 × 50 ms = 3.2 s of them at most, by default) — the
  e-stop then reads as stale, the safe side.
- **No file**: a first start (said in the log); every message synchronises from zero, as without a file.
  **A file that does not read** — unreadable, not this format, a CRC that does not hold, a value out of range —
  refuses the start naming the file (``SecOcError``, exit 2): the operator removes it to start without it.

The file (JSON): ``{"format": "offroad-pilot/secoc-freshness", "version": 1, "freshness": {"ESTOP": 1234},
"crc32": …}``, the CRC-32 of the freshness object's canonical JSON (sorted keys, no spaces), so a flipped digit
is refused rather than resumed from.
"""

from __future__ import annotations

import json
import math
import threading
import zlib
from pathlib import Path

from can_dbc.secoc import Authenticator, SecOcError
from foundation.output_file import atomic_write_text
from foundation.realtime.thread_scheduling import ThreadRole, enter_thread

FORMAT = "offroad-pilot/secoc-freshness"
VERSION = 1
MAX_FRESHNESS = 2**63  # a value at or above this is not one a sender reached (SecOC's counter is 64 bits)
CONFIG_KEY = "[can] secoc_freshness_file"


def _canonical(freshness: dict[str, int]) -> bytes:
    return json.dumps(freshness, sort_keys=True, separators=(",", ":")).encode()


def freshness_text(freshness: dict[str, int]) -> str:
    """The state file's content for ``freshness`` (by message: the last accepted full value)."""
    body = {k: int(v) for k, v in sorted(freshness.items())}
    return json.dumps({"format": FORMAT, "version": VERSION, "freshness": body,
                       "crc32": zlib.crc32(_canonical(body))}, indent=1) + "\n"


def write_freshness(path: str | Path, freshness: dict[str, int]) -> None:
    """Write the state file whole (temporary name, fsync, rename, fsync of the directory)."""
    atomic_write_text(path, freshness_text(freshness))


def read_freshness(path: str | Path) -> dict[str, int] | None:
    """The state file's values by message; None where there is no file (a first start). ``SecOcError`` naming
    the file for one that does not read (see the module docstring)."""
    path = Path(path)

    def refuse(why: str) -> SecOcError:
        return SecOcError(f"{path}: the SecOC freshness state does not read ({why}); remove it to start without "
                          f"it ({CONFIG_KEY}: until each message's first frame, a frame recorded before may then be "
                          f"accepted once)")

    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError) as exc:
        raise refuse(f"cannot read it: {exc}") from None
    try:
        state = json.loads(text)
    except ValueError as exc:
        raise refuse(f"not JSON: {exc}") from None
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise refuse(f"not a {FORMAT} file")
    if state.get("version") != VERSION:
        raise refuse(f"version {state.get('version')!r}, this reads version {VERSION}")
    freshness, crc = state.get("freshness"), state.get("crc32")
    if not isinstance(freshness, dict):
        raise refuse("no freshness object")
    for name, value in freshness.items():
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < MAX_FRESHNESS:
            raise refuse(f"{name}: {value!r} is not a freshness value (an integer in 0 … 2^63 − 1)")
    if isinstance(crc, bool) or not isinstance(crc, int) or crc != zlib.crc32(_canonical(freshness)):
        raise refuse(f"its crc32 {crc!r} does not match its freshness values")
    return dict(freshness)


def required_margin(write_period_s: float, cycle_ns: dict[str, int]) -> int:
    """The smallest margin that covers the values accepted between two writes of any of the messages (by name:
    their cycle times): ⌈2 × period / cycle⌉ of the fastest."""
    fastest = min(cycle_ns.values())
    return math.ceil(2 * write_period_s * 1e9 / fastest)


def resume_from_file(authenticator: Authenticator, path: str | Path, margin: int) -> str:
    """Resume ``authenticator`` (a receiver's) from the state file at ``path`` + ``margin``; returns what was
    done, in words for the log. ``SecOcError`` (naming the file) for one that does not read, and for a file
    that could not be written later (its directory missing or not writable)."""
    path = Path(path)
    if not path.parent.is_dir():
        raise SecOcError(f"{path}: its directory does not exist ({CONFIG_KEY}; the unit's StateDirectory makes "
                         f"/var/lib/offroad-pilot)")
    values = read_freshness(path)
    if values is None:
        return f"SecOC freshness: no state file {path} — a first start, each message synchronises from zero"
    covered = {k: v for k, v in values.items() if authenticator.covers(k)}
    authenticator.resume(covered, margin)
    missing = sorted(authenticator.names - set(covered))
    words = ", ".join(f"{k} above {v + margin}" for k, v in sorted(covered.items())) or "no message of this receiver"
    return f"SecOC freshness resumed from {path} (+{margin}): {words}" + \
        (f"; {', '.join(missing)} not in it: synchronised from zero" if missing else "")


def resume_configured(authenticator: Authenticator, can_config, cycle_ns: dict[str, int]) -> str:
    """Resume a receiver as ``[can]`` says (``secoc_freshness_file``, ``secoc_freshness_margin``), after checking
    that the margin covers ``secoc_freshness_write_period_s`` for the authenticated messages' cycle times
    (``cycle_ns``, by message; ``SecOcError`` naming both keys where it does not). Sets and returns
    ``authenticator.resumed_from``."""
    cycles = {n: cycle_ns[n] for n in authenticator.names if cycle_ns.get(n)}
    margin, period = can_config.secoc_freshness_margin, can_config.secoc_freshness_write_period_s
    if cycles:
        need = required_margin(period, cycles)
        if margin < need:
            fastest = min(cycles, key=cycles.get)
            raise SecOcError(f"[can] secoc_freshness_margin {margin} is below the {need} values {fastest} (every "
                             f"{cycles[fastest] / 1e6:g} ms) can be accepted in two of secoc_freshness_write_period_s "
                             f"= {period:g} s: raise the margin or write more often")
    authenticator.resumed_from = resume_from_file(authenticator, can_config.secoc_freshness_file, margin)
    return authenticator.resumed_from


class FreshnessPersister:
    """Writes ``authenticator``'s accepted freshness to ``path`` from a thread of its own, every
    ``write_period_s`` where a value changed, and at ``close`` (a clean stop); see the module docstring.
    ``writes`` and ``failures`` count the writes; ``last_error`` names the last failure."""

    def __init__(self, authenticator: Authenticator, path: str | Path, write_period_s: float = 1.0,
                 values=None) -> None:
        if not write_period_s > 0:
            raise ValueError(f"FreshnessPersister: write_period_s must be > 0, got {write_period_s!r}")
        self.path = Path(path)
        self.write_period_s = float(write_period_s)
        self._values = values if values is not None else authenticator.accepted_freshness
        self._written: dict[str, int] | None = self._values()  # the resumed values (file + margin): written once a value moves past them
        if self._written == {}:
            self._written = None
        self.writes = self.failures = 0
        self.last_error: str | None = None
        self._stop = threading.Event()
        self._lock = threading.Lock()  # one write at a time: the thread's and close()'s
        self._thread = threading.Thread(target=self._run, name="secoc-freshness-writer", daemon=True)
        self._thread.start()

    def write_if_changed(self) -> bool:
        """Write the file if a value changed since the last write; whether it wrote."""
        with self._lock:
            values = self._values()
            if not values or values == self._written:
                return False
            try:
                write_freshness(self.path, values)
            except OSError as exc:
                self.failures += 1
                self.last_error = f"{self.path}: cannot write the SecOC freshness state: {exc}"
                return False
            self._written = values
            self.writes += 1
            return True

    def abandon(self) -> None:
        """Stop the thread without a last write (after a failure; what a kill leaves: the file keeps the last
        periodic write); idempotent."""
        self._stop.set()
        self._thread.join()

    def close(self) -> None:
        """Stop the thread and write the last values (a clean stop); idempotent."""
        if not self._stop.is_set():
            self._stop.set()
            self._thread.join()
        self.write_if_changed()

    def _run(self) -> None:
        enter_thread(ThreadRole.SERVICE)  # ordinary scheduling under [realtime], never the loop's
        while not self._stop.wait(self.write_period_s):
            self.write_if_changed()

    def __enter__(self) -> "FreshnessPersister":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
