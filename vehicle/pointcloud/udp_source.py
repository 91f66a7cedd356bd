"""Velodyne data packets from a UDP socket -> ``PointCloudFrame``s (a real sensor's or the simulator's).

A receive thread (I/O needs one, docs/design.md §3) reads datagrams and feeds a packet decoder (an
``Hdl64Decoder`` from ``calibration``, or any decoder given, e.g. a ``VelodyneStreamDecoder``; built
from a ``LidarConfig`` by ``configured_source.point_cloud_source``); an optional ``on_packet(payload,
receive_ns)`` sees every datagram first (the packet recorder; its exceptions are counted in
``record_errors``, never raised); a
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
import time
from collections.abc import Callable

from foundation.realtime.thread_scheduling import ThreadRole, enter_thread
from vehicle.pointcloud.hdl64_calibration import Hdl64Calibration
from vehicle.pointcloud.hdl64_decoder import Hdl64Decoder, Hdl64DecoderCounters, Hdl64Revolution
from vehicle.pointcloud.hdl64_packet import PACKET_SIZE
from vehicle.pointcloud.source import PointCloudFrame, PointCloudSource, PointCloudStats

RECEIVE_BUFFER_BYTES = 8 << 20
_POLL_INTERVAL_S = 0.05  # how often the receive thread checks for close()


class UdpPointCloudSource(PointCloudSource):
    """Listens on ``host:port`` (port 0: a free port, see ``.port``) for Velodyne data packets."""

    def __init__(self, port: int, host: str = "127.0.0.1", *, calibration: Hdl64Calibration | None = None,
                 min_column_fraction: float = 0.5, max_packet_gap_us: int = 20_000, decoder=None,
                 on_packet: Callable[[bytes, int], object] | None = None,
                 clock_ns: Callable[[], int] = time.monotonic_ns):
        """Give ``calibration`` (an ``Hdl64Decoder`` is made with ``min_column_fraction``,
        ``max_packet_gap_us``) or a ready ``decoder``. Raises OSError if the address cannot be bound
        (in use, no such interface): at start-up, before anything moves."""
        if (calibration is None) == (decoder is None):
            raise ValueError("UdpPointCloudSource needs exactly one of calibration= or decoder=")
        self._decoder = decoder if decoder is not None else Hdl64Decoder(calibration, min_column_fraction,
                                                                         max_packet_gap_us)
        self._on_packet, self._clock_ns = on_packet, clock_ns
        self.record_errors = 0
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
        self._thread = threading.Thread(target=self._receive, name=f"lidar-udp-{self.port}", daemon=True)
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
        enter_thread(ThreadRole.SENSOR_RECEIVE)  # its scheduling under [realtime]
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
            if self._on_packet is not None:
                try:
                    self._on_packet(payload, self._clock_ns())
                except Exception:  # noqa: BLE001 - recording must never stop the receiving
                    self.record_errors += 1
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
    def decoder_counters(self) -> Hdl64DecoderCounters:  # a VelodyneDecoderCounters for a calibrated stream
        """A snapshot of the decoder's detailed counters (rejections by reason, late firings)."""
        with self._lock:
            return self._counters
