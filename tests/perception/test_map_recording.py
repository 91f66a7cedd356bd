"""Maps recorded by `offroad sim` as Foxglove Grids; `offroad maps` replays a frame to the same maps."""

from __future__ import annotations

import json

import numpy as np
import pytest
from foxglove_schemas_protobuf.Grid_pb2 import Grid
from mcap.reader import make_reader

from foundation.mcap.foxglove_messages import grid_layers
from lab.maps.map_replay import RecordingError, replay_frame
from offroad.main import main
from perception.map_channels import GRID_FIELDS, MAP_INFO, MAPS, ego_from_info, map_to_world_xy

DURATION_S = 2


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("maps")
    cfg = tmp / "small.toml"
    cfg.write_text("[terrain]\nextent_m = 100.0\n")
    out = tmp / "run.mcap"
    assert main(["sim", "--scenario", "cross", "--duration", str(DURATION_S), "--out", str(out),
                 "--config", str(cfg), "--no-progress"]) == 0
    return out


def _messages(path, topic):
    with open(path, "rb") as fh:
        return [m for _, _, m in make_reader(fh).iter_messages(topics=[topic])]


def test_replay_of_a_recorded_scan_gives_the_recorded_maps(recording):
    replay = replay_frame(recording, 12)
    assert replay.frames_in_file == 10 * DURATION_S  # 10 Hz × 2 s
    rec = replay.recorded_layers
    assert set(rec) == set(GRID_FIELDS)
    for name in GRID_FIELDS:
        ours = replay.stack.observed_level if name == "observed_level" else replay.stack.layer(name)
        np.testing.assert_array_equal(rec[name], ours.astype(np.float32))  # bit-exact: same inputs, same step
    assert replay.stack.binned.points_used > 20_000


def test_grid_is_posed_at_the_ego_in_the_world_frame(recording):
    grid = Grid.FromString(_messages(recording, MAPS)[3].data)
    info = json.loads(_messages(recording, MAP_INFO)[3].data)
    yaw = info["ego"]["yaw_rad"]
    assert grid.frame_id == "map" and grid.column_count == 128 and grid.cell_size.x == 0.5
    assert grid.pose.orientation.z == pytest.approx(np.sin(yaw / 2)) and grid.pose.orientation.w == pytest.approx(np.cos(yaw / 2))
    # Cell (row 20, col 30) centre: map (−10 + 30.5 · 0.5, −32 + 20.5 · 0.5) = (5.25, −21.75); through the pose:
    c, s = np.cos(yaw), np.sin(yaw)
    local = np.array([30.5 * 0.5, 20.5 * 0.5])
    via_pose = np.array([grid.pose.position.x, grid.pose.position.y]) + [c * local[0] - s * local[1],
                                                                         s * local[0] + c * local[1]]
    ego, _ = ego_from_info(info)
    np.testing.assert_allclose(via_pose, map_to_world_xy(ego, (5.25, -21.75)), atol=1e-9)
    layers = grid_layers(grid)
    assert layers["elevation_m"].shape == (128, 128) and np.isfinite(layers["potential"]).all()


def test_cli_renders_a_png_and_reports_the_replay(recording, tmp_path, capsys):
    out = tmp_path / "maps.png"
    assert main(["maps", str(recording), "--frame", "5", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "replay vs recorded grid: max |Δ| = 0;" in capsys.readouterr().out


def test_cli_names_a_frame_out_of_range(recording, tmp_path, capsys):
    assert main(["maps", str(recording), "--frame", "20", "--out", str(tmp_path / "x.png")]) == 2
    assert "frame 20 out of range: the file holds 20 scans (frames 0–19)" in capsys.readouterr().err


def test_missing_and_non_mcap_files_are_named(tmp_path, capsys):
    assert main(["maps", str(tmp_path / "none.mcap")]) == 2
    assert "none.mcap: no such recording" in capsys.readouterr().err
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    with pytest.raises(RecordingError, match="junk.mcap: not a readable MCAP file"):
        replay_frame(junk, 0)


def test_a_run_recorded_without_maps_says_how_to_get_them(tmp_path):
    cfg = tmp_path / "nomaps.toml"
    cfg.write_text("[terrain]\nextent_m = 100.0\n[recording]\nmaps = false\n")
    out = tmp_path / "nomaps.mcap"
    assert main(["sim", "--scenario", "base", "--duration", "0.5", "--out", str(out), "--config", str(cfg),
                 "--no-progress"]) == 0
    assert _messages(out, MAPS) == []
    with pytest.raises(RecordingError, match=r"no /perception/map_info channel \(record with \[recording\] maps = true\)"):
        replay_frame(out, 0)
