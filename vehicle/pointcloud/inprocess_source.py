"""A point-cloud source the simulator fills directly, in the same process (no packets, no quantisation).

``push(frame)`` from the simulator (any thread); ``poll`` hands over the newest pushed frame once.
A frame pushed while the previous one was not yet polled replaces it (counted as superseded).
``PointCloudFrame`` checks shapes and dtypes when it is made, so a bad frame raises in the
simulator that built it, never in the consumer that polls.
"""

from __future__ import annotations

import threading

from vehicle.pointcloud.source import PointCloudFrame, PointCloudSource, PointCloudStats


class InProcessPointCloudSource(PointCloudSource):
    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._latest: PointCloudFrame | None = None
        self._frames = 0
        self._incomplete = 0
        self._superseded = 0
        self._closed = False

    def push(self, frame: PointCloudFrame) -> None:
        """Offer one revolution. Raises TypeError for anything but a ``PointCloudFrame``; ignored after close."""
        if not isinstance(frame, PointCloudFrame):
            raise TypeError(f"push expects a PointCloudFrame, got {type(frame).__name__}")
        with self._lock:
            if self._closed:
                return
            if self._latest is not None:
                self._superseded += 1
            self._latest = frame
            self._frames += 1
            self._incomplete += not frame.complete

    def poll(self, now_ns: int) -> PointCloudFrame | None:
        with self._lock:
            frame, self._latest = self._latest, None
        return frame

    @property
    def stats(self) -> PointCloudStats:
        with self._lock:
            return PointCloudStats(frames=self._frames, incomplete_frames=self._incomplete,
                                   superseded_frames=self._superseded)

    def close(self) -> None:
        with self._lock:
            self._closed = True
            self._latest = None
