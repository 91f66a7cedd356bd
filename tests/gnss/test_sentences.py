"""The simulator's NMEA writer: checksums, fields pynmea2 reads back with its strict check, and the
meridian convergence between world yaws and true bearings."""

import datetime
import math

import numpy as np
import pynmea2
import pytest

from sim_bridge.sensors.gnss import Gnss
from sim_bridge.sensors.nmea_sentences import epoch_from_measurement, epoch_sentences, sentence
from sim_bridge.sim_config import GnssConfig
from vehicle.gnss.grid_north import GridNorth
from vehicle.gnss.sentence_parser import checksum

UTC = datetime.datetime(2026, 12, 24, 6, 0, 0, 100_000, tzinfo=datetime.timezone.utc)


def test_checksum_of_a_published_sentence():
    # pynmea2's own example sentence ends in *6D: the XOR of every character between $ and *
    body = "GPGGA,184353.07,1929.045,S,02410.506,E,1,04,2.6,100.00,M,-33.9,M,,0000"
    assert checksum(body) == 0x6D
    assert sentence(body) == f"${body}*6D\r\n"


def test_meridian_convergence_at_the_desert_origin(frame):
    north = GridNorth(frame)
    # 94.6° E is 1.6° east of zone 46's central meridian (93° E): γ ≈ atan(tan 1.6° · sin 40.05°) = 1.0297°
    gamma = math.degrees(north.north_yaw_rad(40.05, 94.6) - math.pi / 2)
    assert gamma == pytest.approx(math.degrees(math.atan(math.tan(math.radians(1.6)) * math.sin(math.radians(40.05)))),
                                  abs=1e-4)
    # a true bearing of 90° (true east) is the yaw γ: true east lies 1.03° counter-clockwise of grid east here
    assert north.yaw_from_bearing(90.0, 40.05, 94.6) == pytest.approx(math.radians(gamma), abs=1e-9)
    assert north.bearing_from_yaw(north.yaw_from_bearing(123.4, 40.05, 94.6), 40.05, 94.6) == pytest.approx(123.4)


def test_every_written_sentence_parses_strictly(frame):
    north = GridNorth(frame)
    m = Gnss(GnssConfig(), frame, np.random.default_rng(0)).measure(np.array([10.0, 5.0, 1.6]),
                                                                    np.array([3.0, 4.0, 0.0]), 0, 0.0)
    lines = epoch_sentences(epoch_from_measurement(m, north, UTC, heading_yaw_rad=0.5),
                            types=("GGA", "RMC", "VTG", "HDT", "THS", "GST"))
    assert [line[3:6] for line in lines] == ["GGA", "RMC", "VTG", "HDT", "THS", "GST"]
    parsed = [pynmea2.parse(line.strip(), check=True) for line in lines[:4] + lines[5:]]  # pynmea2 has no THS
    gga, rmc, vtg, hdt, gst = parsed
    assert gga.latitude == pytest.approx(m.latitude_deg, abs=2e-9)  # 1e-7 minutes = 1.7e-9 degrees
    assert gga.longitude == pytest.approx(m.longitude_deg, abs=2e-9)
    assert int(gga.gps_qual) == 4 and int(gga.num_sats) == 14
    speed = math.hypot(m.velocity_enu_mps[0], m.velocity_enu_mps[1])  # ≈ 5 m/s = 9.72 kn
    assert float(rmc.spd_over_grnd) == pytest.approx(speed / (1852 / 3600), abs=1e-3)
    assert float(vtg.spd_over_grnd_kmph) == pytest.approx(speed * 3.6, abs=1e-3)
    # the course: the world direction atan2(4, 3) = 53.13° from east, 36.87° from grid north, plus γ = 1.03°
    assert float(vtg.true_track) == pytest.approx(north.bearing_from_yaw(
        math.atan2(m.velocity_enu_mps[1], m.velocity_enu_mps[0]), m.latitude_deg, m.longitude_deg), abs=0.005)
    assert float(hdt.heading) == pytest.approx(90.0 - math.degrees(0.5) + 1.0297, abs=2e-3)  # 62.382°
    assert float(gst.std_dev_latitude) == pytest.approx(0.02)


def test_no_fix_epoch_has_empty_position(frame):
    cfg = GnssConfig(outages=[{"start_s": 0.0, "duration_s": 1.0}])
    m = Gnss(cfg, frame, np.random.default_rng(0)).measure(np.zeros(3), np.zeros(3), 0, 0.5)
    gga, rmc, vtg = epoch_sentences(epoch_from_measurement(m, GridNorth(frame), UTC))  # no GST without a fix
    assert gga.startswith("$GNGGA,060000.10,,,,,0,00,99.0,") and ",V," in rmc
    assert pynmea2.parse(vtg.strip(), check=True).faa_mode == "N"
