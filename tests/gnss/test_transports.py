"""The receive side with real parts: a UDP socket on loopback and a pseudo-terminal opened with pyserial."""

import os
import socket
import time

import pytest

from sim_bridge.sensors.nmea_sentences import sentence
from vehicle.gnss import NmeaConfig, open_nmea_source

GGA = "GNGGA,060000.00,4003.0000000,N,09436.0000000,E,4,14,0.8,1200.000,M,0.0,M,,"
VTG = "GNVTG,90.00,T,,M,5.832,N,10.800,K,R"  # 10.8 km/h = 3.0 m/s due (true) east
HDT = "GNHDT,90.000,T"


def burst() -> bytes:
    return (sentence(GGA) + sentence(VTG) + sentence(HDT) + sentence(GGA[:-5] + "ZZ,M,,")).encode()  # last: parse


def poll_until(source, predicate, timeout_s=3.0):
    """Poll like the control loop (every 10 ms) until ``predicate(batches)``; all batches seen."""
    batches, deadline = [], time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        batches.append(source.poll(time.monotonic_ns()))
        if predicate(batches):
            return batches
        time.sleep(0.01)
    raise AssertionError(f"nothing arrived in {timeout_s} s; stats {source.stats}")


def check(batches, source):
    fixes = [f for b in batches for f in b.fixes]
    headings = [h for b in batches for h in b.headings]
    assert len(fixes) == 1 and len(headings) == 1
    fix = fixes[0]
    assert fix.latitude_deg == pytest.approx(40.05) and fix.longitude_deg == pytest.approx(94.6)  # 40° 3', 94° 36'
    assert fix.fix_type == 4 and fix.satellites == 14
    assert fix.horizontal_std_m == pytest.approx(0.8 * 0.03)  # no GST: HDOP × uere_rtk_fixed_m
    # true east at the frame origin is the world yaw γ = 1.0297° (the meridian convergence)
    assert fix.course_over_ground_rad == pytest.approx(0.017972, abs=1e-5)
    assert fix.ground_speed_mps == pytest.approx(3.0)
    assert headings[0].yaw_rad == pytest.approx(0.017972, abs=1e-5)
    s = source.stats
    assert (s.accepted, s.rejected_parse, s.rejected) == (3, 1, 1)  # the altitude "ZZ" is not a number


def test_udp_round_trip_on_loopback(frame):
    source = open_nmea_source(NmeaConfig(source="udp", bind_host="127.0.0.1", port=0), frame)
    try:
        port = source.transport.port
        assert source.transport.host == "127.0.0.1" and port > 0 and source.receiving
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            data = burst()
            tx.sendto(data[:50], ("127.0.0.1", port))  # a sentence split over two datagrams
            tx.sendto(data[50:], ("127.0.0.1", port))
        check(poll_until(source, lambda bs: any(b.fixes for b in bs)), source)
    finally:
        source.close()
    assert not source.receiving
    source.close()  # idempotent


def test_serial_over_a_pseudo_terminal(frame):
    master, slave = os.openpty()
    try:
        source = open_nmea_source(NmeaConfig(source="serial", device=os.ttyname(slave), baudrate=115200), frame)
        try:
            data = burst()
            for i in range(0, len(data), 16):  # as a UART delivers it: in pieces
                os.write(master, data[i:i + 16])
            check(poll_until(source, lambda bs: any(b.fixes for b in bs)), source)
        finally:
            source.close()
    finally:
        os.close(master)
        os.close(slave)


def test_a_port_that_does_not_open_fails_at_start(frame, tmp_path):
    with pytest.raises(OSError):
        open_nmea_source(NmeaConfig(source="serial", device=str(tmp_path / "no-such-tty")), frame)
