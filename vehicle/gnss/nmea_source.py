"""An NMEA receiver as a source the control loop polls: a receive thread reads the bytes, ``poll`` hands over
the fixes and headings decoded since the last poll.

Like the LiDAR's UDP source (vehicle/pointcloud/udp_source.py), the thread exists because I/O needs one
(docs/design.md §3): reads block, the 100 Hz loop must not. ``poll(now_ns)`` never blocks and never raises;
it first ends an epoch the line has been quiet on for ``epoch_gap_s`` (``now_ns`` must be on the source's
clock, ``time.monotonic_ns`` onboard), so a fix does not wait for the thread's next wake-up. Read errors
are counted and the thread carries on; a malformed sentence is counted by cause (``stats``) and dropped.
The byte transport (a serial port, a UDP socket: serial_transport.py, udp_transport.py) is injected, and
so is the clock that stamps arrivals.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Protocol

from foundation.realtime.thread_scheduling import ThreadRole, enter_thread
from vehicle.gnss.nmea_decoder import NmeaBatch, NmeaDecoder
from vehicle.gnss.nmea_stats import NmeaStats


class ByteTransport(Protocol):
    def read(self) -> bytes:
        """What arrived, waiting at most the transport's short timeout (b"": nothing). May raise OSError."""

    def close(self) -> None: ...


class NmeaSource:
    def __init__(self, transport: ByteTransport, decoder: NmeaDecoder,
                 clock: Callable[[], int] = time.monotonic_ns, name: str = "nmea"):
        self.transport = transport  # public: a UDP transport's bound .port
        self._decoder = decoder
        self._clock = clock
        self._lock = threading.Lock()
        self._closed = threading.Event()
        self._thread = threading.Thread(target=self._receive, name=f"{name}-rx", daemon=True)
        self._thread.start()

    def poll(self, now_ns: int) -> NmeaBatch:
        """The fixes and headings decoded since the last poll (empty ones when none). Never raises."""
        with self._lock:
            self._decoder.flush_if_quiet(now_ns)
            return self._decoder.take()

    @property
    def stats(self) -> NmeaStats:
        with self._lock:
            return self._decoder.stats

    @property
    def receiving(self) -> bool:
        """True while the receive thread runs (until ``close``)."""
        return self._thread.is_alive()

    def close(self) -> None:
        """Stop the thread and release the port. Idempotent."""
        self._closed.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        try:
            self.transport.close()
        except OSError:
            pass

    def __enter__(self) -> "NmeaSource":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _receive(self) -> None:
        enter_thread(ThreadRole.SENSOR_RECEIVE)  # its scheduling under [realtime]
        while not self._closed.is_set():
            try:
                data = self.transport.read()
            except Exception:  # OSError, serial.SerialException (an OSError too), a port that vanished
                if self._closed.is_set():
                    return
                with self._lock:
                    self._decoder.receive_error()
                self._closed.wait(0.05)  # a failing port is not spun on
                continue
            now_ns = self._clock()
            with self._lock:
                try:
                    if data:
                        self._decoder.feed(data, now_ns)
                    self._decoder.flush_if_quiet(now_ns)
                except Exception:  # the decoder counts what it rejects; this only keeps the thread alive
                    self._decoder.receive_error()
