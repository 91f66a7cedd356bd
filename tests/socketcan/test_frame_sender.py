"""``sim_bridge.frame_sender`` on a real SocketCAN socket: the frames a second socket on the link receives are
the ones sent, classic and FD, 11- and 29-bit; a link that is down fails the frame with python-can's error,
naming the cause, and the next frame after it comes back up goes out."""

from __future__ import annotations

import errno
import subprocess

import can
import pytest

from sim_bridge.frame_sender import frame_sender


def _key(m: can.Message) -> tuple:
    return m.arbitration_id, m.is_extended_id, m.is_fd, bytes(m.data)


def test_frames_arrive_as_sent_in_one_write_each(vcan, socketcan_bus):
    tx, rx = socketcan_bus(vcan, fd=True), socketcan_bus(vcan, fd=True)
    send = frame_sender(tx)
    assert send != tx.send  # the one-call path, not python-can's select-then-write
    frames = [can.Message(arbitration_id=0x123, data=bytes([1, 2, 3]), is_extended_id=False),
              can.Message(arbitration_id=0x1ABCDE0, data=bytes(range(8)), is_extended_id=True),
              can.Message(arbitration_id=0x200, data=bytes(range(12)), is_fd=True, is_extended_id=False)]
    for m in frames:
        send(m)
    got = [rx.recv(timeout=1.0) for _ in frames]
    assert [_key(m) for m in got] == [_key(m) for m in frames]  # 3 frames, in order, bit for bit
    assert rx.recv(timeout=0.05) is None  # and nothing else


def test_a_link_down_fails_the_frame_naming_why_and_up_again_sends(vcan, socketcan_bus):
    tx, rx = socketcan_bus(vcan), socketcan_bus(vcan)
    send = frame_sender(tx)
    subprocess.run(["ip", "link", "set", "down", vcan], check=True)
    with pytest.raises(can.CanOperationError) as raised:
        send(can.Message(arbitration_id=0x100, data=b"\x01", is_extended_id=False))
    assert raised.value.error_code == errno.ENETDOWN and "Failed to transmit" in str(raised.value)
    subprocess.run(["ip", "link", "set", "up", vcan], check=True)
    send(can.Message(arbitration_id=0x101, data=b"\x02", is_extended_id=False))
    with pytest.raises(can.CanOperationError) as told:  # the receiving socket says once that the link went down
        rx.recv(timeout=1.0)
    assert told.value.error_code == errno.ENETDOWN
    got = rx.recv(timeout=1.0)  # then reads on: the frame sent after the link came back up
    assert got is not None and _key(got) == (0x101, False, False, b"\x02")
