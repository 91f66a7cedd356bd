"""`offroad vehicle-sim` as a vehicle of another protocol: it speaks the comma body's DBC through the signal map,
sends its GNSS as NMEA 0183 over UDP and its LiDAR as VLP-16 packets cast through the sensor's calibration,
all to loopback listeners in this test."""

import socket
from pathlib import Path

import can
import cantools
import pynmea2

from offroad.main import main

DATA = Path(__file__).resolve().parents[1] / "data"
BODY = DATA / "third_party" / "opendbc" / "comma_body.dbc"


def _listener() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.setblocking(False)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
    return s


def _drain(s: socket.socket) -> list[bytes]:
    out = []
    while True:
        try:
            out.append(s.recv(65536))
        except BlockingIOError:
            return out


def test_vehicle_sim_speaks_the_body_protocol_nmea_and_calibrated_packets(tmp_path, capsys):
    nmea, lidar = _listener(), _listener()
    bus = can.Bus(interface="virtual", channel="vehicle-sim-outputs")
    try:
        rc = main(["vehicle-sim", "--scenario", "base", "--bus", "virtual:vehicle-sim-outputs", "--duration", "1.0",
                   "--dbc", str(BODY), "builtin", "--signal-map", str(DATA / "vehicle_protocols" / "comma_body.toml"),
                   "--nmea-port", str(nmea.getsockname()[1]), "--lidar-port", str(lidar.getsockname()[1]),
                   "--lidar-model", "vlp16", "--lidar-steps", "120"])
        assert rc == 0, capsys.readouterr().err
        frames = []
        while (m := bus.recv(timeout=0.0)) is not None:
            frames.append(m)
    finally:
        bus.shutdown()
    ids = {f.arbitration_id for f in frames}
    # the body's MOTORS_DATA and VAR_VALUES for the status; the built-in ESTOP, IMU and ATTITUDE; no GNSS frames
    assert {0x201, 0x202, 0x080, 0x210, 0x211, 0x220} <= ids and not ids & {0x230, 0x231, 0x232, 0x233, 0x200}
    motors = [f for f in frames if f.arbitration_id == 0x201]
    assert len(motors) >= 45  # 1 s at 20 ms: 50 sent, a virtual bus keeps them all (a few at start may be early)
    body = cantools.database.load_file(BODY)
    speeds = [body.decode_message(0x201, bytes(f.data))["SPEED_L"] for f in motors]
    assert max(abs(v) for v in speeds) <= 12  # standing: the odometer's noise only, under 0.1 m/s × 116.455 rpm
    epochs = _drain(nmea)
    assert len(epochs) == 10  # 1 s of 10 Hz GNSS, one datagram per epoch
    sentences = [pynmea2.parse(line) for line in epochs[0].decode().split("\r\n") if line]  # checksums checked
    assert [s.sentence_type for s in sentences] == ["GGA", "RMC", "VTG", "GST"]  # no heading source: no HDT
    packets = _drain(lidar)
    # VLP-16: 12 blocks of 2 firings per packet; 120 azimuth steps = 5 packets a revolution, 10 revolutions
    assert len(packets) == 50 and all(len(p) == 1206 for p in packets)
    assert all(p[-1] == 0x22 for p in packets)  # the factory byte's product id: VLP-16
    nmea.close()
    lidar.close()
