"""The controller's CAN I/O on real SocketCAN sockets (vcan): frames cross with their checks, the kernel's receive
filters keep other ids out, error frames are counted, a link that goes down and comes back, candump's capture
matching `offroad log export --format candump` frame for frame, canplayer replaying an export into the parser,
and the unit's bring-up command against a vcan link."""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import can

from can_dbc.signal_routes import ProtocolEncoder
from can_dbc.vehicle_protocol import builtin_protocol
from offroad.commands.log import export_can
from offroad.main import main
from vehicle.can_io.receiver import CanReceiveThread
from vehicle.can_io.rx_validator import RxValidator
from vehicle.can_io.transmitter import CanTransmitter, allowed_ids_for_sender
from vehicle.logging.runtime_log import RuntimeLog
from vehicle.runtime.bus_spec import open_bus

PROTOCOL = builtin_protocol()
COMMAND = {"LEFT_SPEED_CMD": 1.5, "RIGHT_SPEED_CMD": -0.5, "ENABLE": 1}


def _commands(n: int) -> list[can.Message]:
    enc = ProtocolEncoder(PROTOCOL)
    return [f for _ in range(n) for f in enc.encode("TRACK_SPEED_CMD", COMMAND)]


def _wait(predicate, timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return predicate()


def test_commands_cross_a_vcan_link_and_pass_every_check(vcan, socketcan_bus):
    controller, ecu = socketcan_bus(vcan), socketcan_bus(vcan)
    tx = CanTransmitter(controller, allowed_ids_for_sender(PROTOCOL))
    rx = RxValidator(PROTOCOL, ["TRACK_SPEED_CMD"])
    with CanReceiveThread(ecu) as receiver:
        for frame in _commands(200):
            assert tx.send(frame)
            time.sleep(0.001)  # 1 kHz: a real bus's pace, well inside the socket's buffer
        assert _wait(lambda: receiver.received == 200)
        for stamp, msg in receiver.drain_stamped():
            assert rx.accept(msg, stamp).ok
    assert tx.sent == 200 and tx.bus_errors == 0 and rx.accepted["TRACK_SPEED_CMD"] == 200 and not rx.rejections
    assert receiver.dropped == 0  # the receive thread kept up: nothing dropped from its queue


def test_the_kernels_filters_pass_only_what_the_controller_reads(vcan, socketcan_bus):
    controller = open_bus("socketcan", vcan, receive=PROTOCOL.received_frames())
    try:
        vehicle = socketcan_bus(vcan)
        status = ProtocolEncoder(PROTOCOL).encode("VEHICLE_STATUS", {"DRIVE_MODE": 1, "VEHICLE_FAULTS": 0,
                                                                     "LEFT_SPEED_MEAS": 0.0, "RIGHT_SPEED_MEAS": 0.0})[0]
        for k in range(50):
            vehicle.send(can.Message(arbitration_id=0x100, data=bytes(8), is_extended_id=False))  # our own command id
            vehicle.send(can.Message(arbitration_id=0x7FF, data=bytes(8), is_extended_id=False))  # nobody's
            vehicle.send(can.Message(arbitration_id=0x200, data=bytes(8), is_extended_id=True))  # 0x200, but 29-bit
            if k % 5 == 0:
                vehicle.send(status)
        got = []
        while (m := controller.recv(timeout=0.2)) is not None:
            got.append(m)
        # 10 statuses of 160 frames: the other 150 never left the kernel
        assert [(m.arbitration_id, m.is_extended_id) for m in got] == [(0x200, False)] * 10
    finally:
        controller.shutdown()


def test_an_error_frame_is_counted_not_fatal(vcan, socketcan_bus):
    controller, other = socketcan_bus(vcan), socketcan_bus(vcan)
    rx = RxValidator(PROTOCOL, ["VEHICLE_STATUS"])
    other.send(can.Message(arbitration_id=0x004, data=bytes(8), is_error_frame=True))  # CAN_ERR_PROT
    msg = controller.recv(timeout=1.0)
    assert msg is not None and msg.is_error_frame
    result = rx.accept(msg, 0)
    assert not result.ok and dict(rx.rejections) == {("error_frame", "UNKNOWN_ID"): 1}


def test_a_link_that_goes_down_is_counted_and_recovered_from(vcan, socketcan_bus):
    controller, ecu = socketcan_bus(vcan), socketcan_bus(vcan)
    tx = CanTransmitter(controller, allowed_ids_for_sender(PROTOCOL))
    frames = _commands(30)
    with CanReceiveThread(ecu) as receiver:
        for f in frames[:10]:
            assert tx.send(f)
        assert _wait(lambda: receiver.received == 10)
        subprocess.run(["ip", "link", "set", "down", vcan], check=True)
        for f in frames[10:20]:
            assert not tx.send(f)  # ENETDOWN: counted, never raised
        assert tx.bus_errors == 10 and "Network is down" in (tx.last_error or "")
        subprocess.run(["ip", "link", "set", "up", vcan], check=True)
        for f in frames[20:]:
            assert tx.send(f)
        assert _wait(lambda: receiver.received == 20)  # the 10 before and the 10 after; none while down
        assert receiver.running
    assert tx.sent == 20


def test_candump_captures_what_the_log_recorded_frame_for_frame(vcan, socketcan_bus, tmp_path):
    capture = tmp_path / "candump.log"
    with capture.open("w") as fh:
        dump = subprocess.Popen(["candump", "-L", vcan], stdout=fh)
    try:
        time.sleep(0.3)  # candump's socket bound before the first frame
        controller = socketcan_bus(vcan)
        tx = CanTransmitter(controller, allowed_ids_for_sender(PROTOCOL))
        frames = _commands(100)
        with RuntimeLog(tmp_path / "log", prefix="vcan", fsync=False) as log:
            for k, f in enumerate(frames):
                assert tx.send(f)
                log.write_can_frame(f, "tx", time.monotonic_ns())
                time.sleep(0.001)
            files = log.files
        time.sleep(0.3)
    finally:
        dump.send_signal(signal.SIGINT)
        dump.wait(5)
    exported = tmp_path / "export.log"
    count, _ = export_can(files[0], "candump", exported)
    assert count == 100
    theirs = [(m.arbitration_id, bytes(m.data)) for m in can.CanutilsLogReader(capture)]
    ours = [(m.arbitration_id, bytes(m.data)) for m in can.CanutilsLogReader(exported)]
    assert ours == theirs and len(ours) == 100  # same ids and bytes, same order (counters 0..15 repeating)
    # canplayer sends the export back onto the link (its channel can0 mapped onto this vcan); the parser accepts
    # every frame: CRC right, counters in sequence
    ecu = socketcan_bus(vcan)
    rx = RxValidator(PROTOCOL, ["TRACK_SPEED_CMD"])
    with CanReceiveThread(ecu) as receiver:
        subprocess.run(["canplayer", "-I", str(exported), f"{vcan}=can0"], check=True, timeout=30)
        assert _wait(lambda: receiver.received == 100)
        for stamp, msg in receiver.drain_stamped():
            rx.accept(msg, stamp)
    assert rx.accepted["TRACK_SPEED_CMD"] == 100 and not rx.rejections


def test_the_units_bring_up_runs_against_a_vcan_link(tmp_path, capsys):
    name = "vcansetup"
    subprocess.run(["ip", "link", "add", "dev", name, "type", "vcan"], check=True)
    try:
        assert Path(f"/sys/class/net/{name}/flags").read_text().strip() == "0x80"  # IFF_NOARP, down
        cfg = tmp_path / "c.toml"
        cfg.write_text(f'[can]\nchannel = "{name}"\n[route]\nfile = "r.gpx"\n')
        assert main(["can-setup", "--config", str(cfg)]) == 0
        flags = int(Path(f"/sys/class/net/{name}/flags").read_text(), 16)
        assert flags & 0x1  # IFF_UP
        assert "up" in capsys.readouterr().out
    finally:
        subprocess.run(["ip", "link", "del", name], check=False)


def test_kernel_timestamps_are_monotonic_per_link(vcan, socketcan_bus):
    a, b = socketcan_bus(vcan), socketcan_bus(vcan)
    for f in _commands(20):
        a.send(f)
    stamps = []
    while (m := b.recv(timeout=0.2)) is not None:
        stamps.append(m.timestamp)
    assert len(stamps) == 20 and stamps == sorted(stamps)
