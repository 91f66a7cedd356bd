"""`offroad run` refuses bad input before anything moves, naming what is wrong."""

from __future__ import annotations

from pathlib import Path

from foundation.config import load_config
from offroad.main import main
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


def _route(tmp_path) -> Path:
    route = tmp_path / "route.csv"
    route.write_text("lat,lon\n36.0,-115.0\n36.0005,-115.0\n")  # ~55 m north
    return route


def _with_planner(tmp_path, planner_toml: str) -> Path:
    f = _config(tmp_path, _route(tmp_path))
    f.write_text(f.read_text() + "[planner]\n" + planner_toml)
    return f


def test_an_unknown_planner_vehicle_names_the_key(tmp_path, capsys):
    assert main(["run", "--config", str(_with_planner(tmp_path, 'vehicle = "truck"\n')), "--duration", "1"]) == 2
    err = capsys.readouterr().err
    assert "planner.vehicle" in err and "tracked" in err and "wheeled" in err
    assert not (tmp_path / "logs").exists()


def test_a_missing_primitive_library_is_named_before_anything_starts(tmp_path, capsys):
    missing = tmp_path / "nowhere.npz"
    assert main(["run", "--config", str(_with_planner(tmp_path, f'library = "{missing}"\n')), "--duration", "1"]) == 2
    err = capsys.readouterr().err
    assert "nowhere.npz" in err and "no such file" in err and "offroad primitives build" in err
    assert not (tmp_path / "logs").exists()  # refused before the bus and the log opened


def test_a_library_for_another_vehicle_is_refused(tmp_path, capsys):
    from planning.primitives.library import default_library_path

    wheeled = default_library_path("wheeled")
    assert main(["run", "--config", str(_with_planner(tmp_path, f'library = "{wheeled}"\n')), "--duration", "1"]) == 2
    err = capsys.readouterr().err
    assert "wheeled.npz" in err and "built for vehicle 'wheeled', not 'tracked'" in err


def test_a_wheeled_planner_cannot_drive_the_tracked_runtime(tmp_path, capsys):
    assert main(["run", "--config", str(_with_planner(tmp_path, 'vehicle = "wheeled"\n')), "--duration", "1"]) == 2
    err = capsys.readouterr().err
    assert "vehicle = 'wheeled'" in err and "track speeds" in err


def test_the_summary_says_how_long_the_start_took(tmp_path):
    import json

    f = _with_planner(tmp_path, 'kind = "route"\n')
    summary = tmp_path / "summary.json"
    assert main(["run", "--config", str(f), "--duration", "0.3", "--summary", str(summary)]) == 0
    s = json.loads(summary.read_text())
    # from the process's start (this test process: pytest's own start counts too) to READY, then the first cycle
    assert s["cycles"] > 0 and 0.0 < s["ready_s"] <= s["first_cycle_s"] < s["ready_s"] + 0.3
