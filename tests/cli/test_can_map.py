"""`offroad can-map` and `offroad run` on a vehicle's own DBC and signal map: what fits is printed, what does
not is refused with the message and signal named, exit 2, before any bus is opened."""

from pathlib import Path

from offroad.main import main

DATA = Path(__file__).resolve().parents[1] / "data"
BODY = DATA / "third_party" / "opendbc" / "comma_body.dbc"
BODY_MAP = DATA / "vehicle_protocols" / "comma_body.toml"


def _config(tmp_path, signal_map: Path, nmea: bool = True) -> Path:
    cfg = tmp_path / "vehicle.toml"
    cfg.write_text(f'[can]\ninterface = "virtual"\nchannel = "can-map-test"\ndbc = ["{BODY}", "builtin"]\n'
                   f'signal_map = "{signal_map}"\n[route]\nfile = "{tmp_path / "route.gpx"}"\n'
                   + ('[nmea]\nsource = "udp"\nport = 0\n' if nmea else ""))
    return cfg


def test_can_map_prints_what_goes_where(capsys, tmp_path):
    assert main(["can-map", "--config", str(_config(tmp_path, BODY_MAP))]) == 0
    out = capsys.readouterr().out
    assert "TRACK_SPEED_CMD -> TORQUE_CMD: LEFT_SPEED_CMD->TORQUE_CMD.TORQUE_L ×100" in out
    assert "VEHICLE_STATUS <- MOTORS_DATA, VAR_VALUES" in out
    assert "the controller sends only: 0x250" in out  # TORQUE_CMD (592); the body has no heartbeat message


def test_a_map_that_does_not_fit_stops_can_map_and_run_by_name(capsys, tmp_path):
    bad = tmp_path / "bad_map.toml"
    bad.write_text(BODY_MAP.read_text().replace('factor = 100.0 }\nRIGHT', 'factor = 150.0 }\nRIGHT'))
    cfg = _config(tmp_path, bad)
    assert main(["can-map", "--config", str(cfg)]) == 2
    err = capsys.readouterr().err
    # ±8.333 m/s × 150 = ±1250 beyond the body's ±1000
    assert "TRACK_SPEED_CMD.LEFT_SPEED_CMD" in err and "TORQUE_CMD.TORQUE_L, outside its DBC range [-1000, 1000]" in err
    assert main(["run", "--config", str(cfg), "--duration", "1"]) == 2  # refused before the route is even read
    assert "TORQUE_CMD.TORQUE_L, outside its DBC range" in capsys.readouterr().err


def test_without_gnss_on_the_bus_or_nmea_can_map_says_what_is_missing(capsys, tmp_path):
    assert main(["can-map", "--config", str(_config(tmp_path, BODY_MAP, nmea=False))]) == 2
    assert "no GNSS fix: map GNSS_LATITUDE and GNSS_LONGITUDE" in capsys.readouterr().err
