import subprocess
import sys

import pytest

from offroad.commands import COMMANDS
from offroad.main import main


def test_help_lists_every_subcommand():
    out = subprocess.run([sys.executable, "-m", "offroad.main", "--help"], capture_output=True, text=True,
                         check=True).stdout
    for name in COMMANDS:
        assert name in out


def test_unknown_scenario_lists_valid_names(capsys, tmp_path):
    assert main(["sim", "--scenario", "moon", "--out", str(tmp_path / "x.mcap")]) == 2
    err = capsys.readouterr().err
    assert "unknown scenario 'moon'" in err and "long_curve" in err and "undulate" in err
    assert not (tmp_path / "x.mcap").exists()  # refused before anything was written


def test_bad_config_is_refused_with_the_key(capsys, tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[lidar]\nbeams = 500\n")
    assert main(["sim", "--config", str(cfg), "--out", str(tmp_path / "x.mcap")]) == 2
    err = capsys.readouterr().err
    assert "lidar.beams" in err and "1 ≤ x ≤ 128" in err


def test_missing_dem_file_is_named(capsys, tmp_path):
    assert main(["sim", "--scenario", str(tmp_path / "none.asc"), "--out", str(tmp_path / "x.mcap")]) == 2
    assert "none.asc: DEM file not found" in capsys.readouterr().err


def test_route_option_refused_for_builtin_scenarios(capsys, tmp_path):
    assert main(["sim", "--scenario", "base", "--route", "0,0;1,1", "--out", str(tmp_path / "x.mcap")]) == 2
    assert "apply to DEM files only" in capsys.readouterr().err


def test_scenarios_command_lists_six(capsys):
    assert main(["scenarios"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [line.split()[0] for line in lines] == ["base", "ramp", "cross", "long_curve", "undulate", "rough"]


def test_missing_subcommand_is_a_usage_error():
    with pytest.raises(SystemExit) as exc:
        main([])
    assert exc.value.code == 2


def test_help_groups_the_commands():
    out = subprocess.run([sys.executable, "-m", "offroad.main", "--help"], capture_output=True, text=True,
                         check=True).stdout
    # each group heading stands before its commands: run (vehicle) < demo (simulator) < train (data) < eval
    at = [out.index(f"\n{group}:\n") for group in ("vehicle", "simulator", "data and training", "evaluation")]
    assert at == sorted(at)
    assert at[0] < out.index("  run ") < at[1] < out.index("  demo ") < at[2] < out.index("  train ") < at[3] \
        < out.index("  eval ")


def test_a_command_whose_extra_is_missing_names_the_extra():
    # pybullet made unimportable, as on the onboard install (no [sim] extra)
    code = "import sys; sys.modules['pybullet'] = None; from offroad.main import main; sys.exit(main(['sim', '--help']))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 2
    assert "offroad sim: error: this command needs pybullet" in out.stderr and "offroad-pilot[sim]" in out.stderr
    assert "Traceback" not in out.stderr
