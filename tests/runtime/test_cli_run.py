"""`offroad run` refuses bad input before anything moves, naming what is wrong."""

from __future__ import annotations

from pathlib import Path

from vehicle.cli.main import main
from vehicle.config.load import load_config
from vehicle.runtime.runtime_config import RuntimeConfig

EXAMPLE = Path(__file__).resolve().parents[2] / "deploy" / "config.example.toml"


def _config(tmp_path, route_file: Path) -> Path:
    f = tmp_path / "run.toml"
    f.write_text(f'[can]\ninterface = "virtual"\nchannel = "cli-test"\n[route]\nfile = "{route_file}"\n'
                 f'[log]\ndirectory = "{tmp_path / "logs"}"\n')
    return f


def test_the_example_deployment_file_is_valid():
    cfg = load_config(EXAMPLE, RuntimeConfig)
    assert cfg.can.channel == "can0" and cfg.lidar.port == 2368 and cfg.vehicle.limits.max_accel_mps2 == 1.5


def test_an_empty_route_file_is_refused_before_the_bus_or_log_open(tmp_path, capsys):
    route = tmp_path / "route.csv"
    route.write_text("lat,lon\n")
    assert main(["run", "--config", str(_config(tmp_path, route)), "--duration", "1"]) == 2
    err = capsys.readouterr().err
    assert "route.csv" in err and "offroad run: error:" in err
    assert not (tmp_path / "logs").exists()  # nothing started: no log directory was even made


def test_a_missing_route_file_is_named(tmp_path, capsys):
    assert main(["run", "--config", str(_config(tmp_path, tmp_path / "nowhere.gpx")), "--duration", "1"]) == 2
    assert "nowhere.gpx" in capsys.readouterr().err


def test_a_config_beyond_the_absolute_caps_names_the_key(tmp_path, capsys):
    f = _config(tmp_path, tmp_path / "r.gpx")
    f.write_text(f.read_text() + "[vehicle.limits]\nmax_speed_mps = 40.0\n")
    assert main(["run", "--config", str(f)]) == 2
    err = capsys.readouterr().err
    assert "vehicle.limits.max_speed_mps" in err and "12" in err  # allowed: 0 < x ≤ 12 m/s
