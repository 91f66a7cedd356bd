"""``sim_bridge.frame_sender`` off SocketCAN: python-can's own ``send``, so a virtual bus carries the frames
unchanged (the SocketCAN path is tested on vcan: tests/socketcan/test_frame_sender.py)."""

import can

from sim_bridge.frame_sender import frame_sender


def test_a_virtual_bus_sends_through_python_can():
    with can.Bus(interface="virtual", channel="frame-sender") as tx, \
            can.Bus(interface="virtual", channel="frame-sender") as rx:
        send = frame_sender(tx)
        assert send == tx.send  # not the SocketCAN socket path
        send(can.Message(arbitration_id=0x321, data=b"\x05\x06", is_extended_id=False))
        got = rx.recv(timeout=1.0)
        assert got is not None and (got.arbitration_id, bytes(got.data)) == (0x321, b"\x05\x06")
