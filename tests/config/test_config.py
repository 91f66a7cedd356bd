import pytest

from foundation.config import ConfigError, load_config, parse_config
from foundation.vehicle_config import ABSOLUTE_MAX_SPEED_MPS
from sim_bridge.sim_config import SimConfig


def test_defaults_are_the_issue_vehicle():
    cfg = SimConfig()
    g = cfg.vehicle.geometry
    assert (g.length_m, g.width_m, g.mass_kg) == (4.0, 2.4, 3000.0)
    assert cfg.vehicle.limits.max_speed_mps == pytest.approx(30 / 3.6)  # 30 km/h = 8.333 m/s


def test_out_of_range_names_key_value_and_range(tmp_path):
    f = tmp_path / "sim.toml"
    f.write_text("[vehicle.limits]\nmax_speed_mps = 50.0\n")
    with pytest.raises(ConfigError) as err:
        load_config(f, SimConfig)
    msg = str(err.value)
    assert str(f) in msg
    assert "vehicle.limits.max_speed_mps" in msg
    assert "50.0" in msg
    assert f"0.0 < x ≤ {ABSOLUTE_MAX_SPEED_MPS}" in msg


def test_every_problem_reported_at_once():
    with pytest.raises(ConfigError) as err:
        parse_config({"physics": {"timestep_s": -1.0}, "lidar": {"beams": 0}}, SimConfig)
    msg = str(err.value)
    assert "physics.timestep_s" in msg and "lidar.beams" in msg
    assert "1 ≤ x ≤ 128" in msg


def test_unknown_key_is_named_with_the_allowed_keys():
    with pytest.raises(ConfigError) as err:
        parse_config({"lidar": {"beamz": 64}}, SimConfig)
    msg = str(err.value)
    assert "lidar.beamz: unknown key" in msg and "beams" in msg


def test_cross_field_rule_gauge_within_width():
    with pytest.raises(ConfigError, match="track_gauge_m .* must be smaller than width_m"):
        parse_config({"vehicle": {"geometry": {"track_gauge_m": 2.6, "width_m": 2.4}}}, SimConfig)


def test_bad_toml_and_missing_file_name_the_file(tmp_path):
    f = tmp_path / "broken.toml"
    f.write_text("[lidar\nbeams = 3")
    with pytest.raises(ConfigError, match="broken.toml: not valid TOML"):
        load_config(f, SimConfig)
    with pytest.raises(ConfigError, match="nope.toml: configuration file not found"):
        load_config(tmp_path / "nope.toml", SimConfig)


def test_valid_file_round_trips(tmp_path):
    f = tmp_path / "ok.toml"
    f.write_text("seed = 7\n[lidar]\nbeams = 32\n[[gnss.outages]]\nstart_s = 1.0\nduration_s = 2.0\n")
    cfg = load_config(f, SimConfig)
    assert cfg.seed == 7 and cfg.lidar.beams == 32
    assert cfg.gnss.outages[0].duration_s == 2.0
