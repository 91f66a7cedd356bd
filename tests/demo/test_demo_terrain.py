"""Your own terrain in one command: `offroad demo --scenario FILE.tif` end to end, its picture, the plot of its log
(`offroad log info --plot`, lab/plots/log_plot.py), and a --config that changes only what it names."""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest
import rasterio
from mcap.reader import make_reader
from pyproj import Transformer

from can_dbc.database import load_database
from lab.plots.log_plot import log_series
from offroad.commands.demo import DEMO_LIDAR_AZIMUTH_STEPS, demo_sim_config
from offroad.main import main
from sim_bridge.sim_config import LidarConfig

SEED = 7
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_a_config_changes_only_the_settings_it_names(tmp_path):
    assert LidarConfig().azimuth_steps == 1024  # `offroad sim`'s default
    assert demo_sim_config(None).lidar.azimuth_steps == DEMO_LIDAR_AZIMUTH_STEPS == 512  # the demo's own default
    seed_only = tmp_path / "seed.toml"
    seed_only.write_text("seed = 3\n\n[lidar]\nmax_range_m = 60.0\n")  # names the LiDAR, not its azimuth steps
    config = demo_sim_config(seed_only)
    assert config.seed == 3 and config.lidar.max_range_m == 60.0
    assert config.lidar.azimuth_steps == 512  # not named: the demo's default, as without --config
    named = tmp_path / "named.toml"
    named.write_text("[lidar]\nazimuth_steps = 1024\n")  # named, even at the library default: kept
    assert demo_sim_config(named).lidar.azimuth_steps == 1024


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    """`offroad demo --scenario hills.tif --max-time 5` on a 120 m GeoTIFF (UTM 33N, 2 m pixels, seeded)."""
    d = tmp_path_factory.mktemp("terrain")
    x = np.arange(61) * 2.0
    heights = 100.0 + 0.02 * x[None, :] + np.random.default_rng(SEED).normal(0.0, 0.01, (61, 61))
    tif = d / "hills.tif"
    with rasterio.open(tif, "w", driver="GTiff", height=61, width=61, count=1, dtype="float32", crs="EPSG:32633",
                       transform=rasterio.Affine(2.0, 0.0, 500_000.0, 0.0, -2.0, 5_000_120.0)) as dst:
        dst.write(heights.astype(np.float32), 1)
    config = d / "small.toml"
    config.write_text(f"seed = {SEED}\n\n[terrain]\nextent_m = 120.0\n")
    out = d / "logs"
    with contextlib.redirect_stdout(io.StringIO()) as printed:
        code = main(["demo", "--scenario", str(tif), "--config", str(config), "--max-time", "5", "--out", str(out),
                     "--no-progress"])
    return tif, out, code, printed.getvalue()


def test_demo_drives_a_geotiff_placed_by_its_georeferencing(demo_run, capsys):
    tif, out, code, printed = demo_run
    assert code == 1  # 5 simulated seconds: the goal, 100 m away, is not reached (1), no error (2)
    names = sorted(p.name for p in out.iterdir())
    assert len(names) == 2 and not [n for n in names if ":" in n], names  # portable names, no ':'
    png, log = (out / n for n in names)
    assert png.read_bytes()[:8] == PNG_MAGIC and log.suffix == ".mcap"
    assert main(["log", "info", str(log)]) == 0
    # told where it was placed: the south-west pixel's centre, x = 500000 + 1, y = 5000120 − 61·2 + 1, in UTM 33N
    lon, lat = Transformer.from_crs("EPSG:32633", "EPSG:4326", always_xy=True).transform(500_001.0, 4_999_999.0)
    assert (f"offroad demo: elevation model {tif}, placed by its georeferencing (EPSG:32633); origin {lat:.7f}, "
            f"{lon:.7f}") in printed


def test_the_plot_of_a_demo_log_shows_its_commands_measurements_and_safety_state(demo_run, capsys):
    tif, out, _, _ = demo_run
    log = next(out.glob("*.mcap"))
    plot = tif.with_name("speeds.png")
    assert main(["log", "info", str(log), "--plot", str(plot)]) == 0
    data = plot.read_bytes()
    assert data[:8] == PNG_MAGIC
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")  # the IHDR chunk
    assert (width, height) == (1000, 600)  # 10 × 6 in at 100 dpi
    # the series plotted are the frames logged: every /can/tx TRACK_SPEED_CMD, decoded here with cantools
    db = load_database()
    command = db.get_message_by_name("TRACK_SPEED_CMD")
    decoded, states = [], []
    with open(log, "rb") as fh:
        for _, channel, m in make_reader(fh).iter_messages(topics=["/can/tx", "/safety/state"]):
            record = json.loads(m.data)
            if channel.topic == "/safety/state":
                states.append(record["state_code"])
            elif record["arbitration_id"] == command.frame_id:
                s = command.decode(bytes.fromhex(record["data"]), decode_choices=False)
                decoded.append((s["LEFT_SPEED_CMD"], s["RIGHT_SPEED_CMD"]))
    series = log_series(log)
    assert len(decoded) == 500  # 100 Hz for 5 s
    np.testing.assert_array_equal(np.column_stack([series.commanded.left_mps, series.commanded.right_mps]), decoded)
    assert np.all(np.diff(series.commanded.t_s) > 0) and series.commanded.t_s[-1] < 5.0
    assert len(series.measured.t_s) == 250  # VEHICLE_STATUS at 50 Hz for 5 s
    assert series.commanded.left_mps.max() > 1.0  # it drove: the commands rose from 0
    # measured follows commanded: at the end, within 0.5 m/s of it (the ECU's ramp lags by a few cycles)
    assert abs(series.measured.left_mps[-1] - series.commanded.left_mps[-1]) < 0.5
    np.testing.assert_array_equal(series.safety_code, states)
    assert series.safety_names[0] == "DISENGAGED" and series.safety_names[1] == "ENGAGED"  # engaged once ready
    # never over the input, nor over the picture just written without --force
    assert main(["log", "info", str(log), "--plot", str(log)]) == 2
    assert main(["log", "info", str(log), "--plot", str(plot)]) == 2
    err = capsys.readouterr().err
    assert "is the input" in err and "exists: pass --force" in err
    assert plot.read_bytes() == data
    assert main(["log", "info", str(log), "--plot", str(plot), "--force"]) == 0


def test_the_plot_reads_a_killed_log(demo_run, tmp_path):
    _, out, _, _ = demo_run
    log = next(out.glob("*.mcap"))
    cut = tmp_path / "killed.mcap"
    cut.write_bytes(log.read_bytes()[: log.stat().st_size // 2])  # a writer killed half-way: no summary, cut short
    series = log_series(cut)
    full = log_series(log)
    assert series.scan.truncated and 0 < len(series.commanded.t_s) < len(full.commanded.t_s)
    n = len(series.commanded.t_s)
    np.testing.assert_array_equal(series.commanded.left_mps, full.commanded.left_mps[:n])  # the first half, as logged
