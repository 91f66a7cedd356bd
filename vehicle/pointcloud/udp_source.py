"""HDL-64E data packets from a UDP socket -> ``PointCloudFrame``s (a real sensor's or the simulator's).

A receive thread (I/O needs one, docs/design.md §3) reads datagrams and feeds an ``Hdl64Decoder``; a
completed revolution waits in a one-frame slot that ``poll`` empties (a newer one replaces it,
counted as superseded). Nothing from the network can raise into the caller: malformed datagrams
are counted and dropped by the decoder, socket errors are counted and the thread carries on.
The socket asks for an 8 MiB receive buffer (the kernel caps it at net.core.rmem_max; a burst-sent
revolution needs ~400 kB on loopback, see sim_bridge/lidar_packets/udp_sender.py).
"""

from __future__ import annotations

import dataclasses
import socket
import threading

from vehicle.pointcloud.hdl64_calibration import Hdl64Calibration
from vehicle.pointcloud.hdl64_decoder import Hdl64Decoder, Hdl64DecoderCounters, Hdl64Revolution
from vehicle.pointcloud.hdl64_packet import PACKET_SIZE
from vehicle.pointcloud.source import PointCloudFrame, PointCloudSource, PointCloudStats

RECEIVE_BUFFER_BYTES = 8 << 20
_POLL_INTERVAL_S = 0.05  # how often the receive thread checks for close()


class UdpPointCloudSource(PointCloudSource):
    """Listens on ``host:port`` (port 0: a free port, see ``.port``) for HDL-64E packets."""

    def __init__(self, port: int, host: str = "127.0.0.1", *, calibration: Hdl64Calibration,
                 min_column_fraction: float = 0.5, max_packet_gap_us: int = 20_000):
        """``min_column_fraction``, ``max_packet_gap_us``: see ``Hdl64Decoder``. Raises OSError if the
        address cannot be bound (in use, no such interface): at start-up, before anything moves."""
        self._decoder = Hdl64Decoder(calibration, min_column_fraction, max_packet_gap_us)
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._socket.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
            self._socket.bind((host, port))
        except OSError:
            self._socket.close()
            raise
        self._socket.settimeout(_POLL_INTERVAL_S)
        self.host, self.port = self._socket.getsockname()[:2]
        self._lock = threading.Lock()
        self._latest: Hdl64Revolution | None = None
        self._stats = PointCloudStats()
        self._counters = dataclasses.replace(self._decoder.counters)
        self._superseded = 0
        self._receive_errors = 0
        self._closed = threading.Event()
        self._thread = threading.Thread(target=self._receive, name=f"hdl64-udp-{self.port}", daemon=True)
        self._thread.start()

    def poll(self, now_ns: int) -> PointCloudFrame | None:
        with self._lock:
            revolution, self._latest = self._latest, None
        return None if revolution is None else revolution.to_frame(now_ns)

    @property
    def stats(self) -> PointCloudStats:
        with self._lock:
            return self._stats

    @property
    def receiving(self) -> bool:
        """True while the receive thread runs (until ``close``)."""
        return self._thread.is_alive()

    def close(self) -> None:
        self._closed.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        self._socket.close()
        with self._lock:
            self._latest = None

    def _receive(self) -> None:
        decoder = self._decoder
        while not self._closed.is_set():
            try:
                payload = self._socket.recv(PACKET_SIZE + 1)  # one byte more, so an oversized datagram shows
            except socket.timeout:
                continue
            except OSError:
                if self._closed.is_set():
                    return
                self._receive_errors += 1
                self._publish([])
                continue
            decoder.add_packet(payload)
            self._publish(decoder.pop_revolutions())

    def _publish(self, revolutions: list[Hdl64Revolution]) -> None:
        """Move finished revolutions into the slot and refresh the stats snapshot (under the lock)."""
        c = self._decoder.counters
        with self._lock:
            self._counters = dataclasses.replace(c)
            for revolution in revolutions:
                if self._latest is not None:
                    self._superseded += 1
                self._latest = revolution
            self._stats = PointCloudStats(
                packets=c.packets, malformed_packets=c.malformed, frames=c.revolutions,
                incomplete_frames=c.incomplete, dropped_frames=c.dropped, superseded_frames=self._superseded,
                receive_errors=self._receive_errors)

    @property
    def decoder_counters(self) -> Hdl64DecoderCounters:
        """A snapshot of the decoder's detailed counters (rejections by reason, late firings)."""
        with self._lock:
            return self._counters
