"""SIGTERM and SIGINT as a request to stop, for the commands that record a simulation (`sim`, `demo`).

The first signal sets ``stop``; the simulation loop checks it every step, ends there and closes its
log the ordinary way (the last chunk, the summary, the footer), so ``kill`` or Ctrl-C leave a complete
file. A second signal raises KeyboardInterrupt at once, for a loop that does not come back; the logs are
kill-safe, so whatever the way out, a file holds every chunk committed before it. A SIGINT ignored when
the command started (a background job of a shell) stays ignored.
"""

from __future__ import annotations

import signal
import threading

_SIGNALS = (signal.SIGTERM, signal.SIGINT)


class StopSignals:
    """``with StopSignals() as signals:`` installs the handlers, and restores the previous ones on exit."""

    def __init__(self):
        self.stop = threading.Event()
        self.signum: int | None = None
        self._previous: dict[int, object] = {}

    def __enter__(self) -> "StopSignals":
        for sig in _SIGNALS:
            if signal.getsignal(sig) is not signal.SIG_IGN:
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()

    def _handle(self, signum: int, _frame) -> None:
        if self.stop.is_set():
            raise KeyboardInterrupt
        self.signum = signum
        self.stop.set()

    @property
    def name(self) -> str | None:
        """The signal that asked to stop (``SIGTERM``, ``SIGINT``); None while none has."""
        return None if self.signum is None else signal.Signals(self.signum).name

    @property
    def exit_status(self) -> int:
        """128 + the signal's number, the shell's status for a command a signal ended (SIGTERM: 143)."""
        return 128 + (self.signum or 0)
