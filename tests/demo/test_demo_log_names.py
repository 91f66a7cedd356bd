"""The names of `offroad demo`'s files hold no ':' (not allowed on Windows or FAT, a host separator to scp),
even for a DEM scenario, whose name is ``dem:<file>``: they are the controller's own form,
``<prefix>_<UTC YYYYmmddTHHMMSS>_<index:03d>.mcap``."""

from __future__ import annotations

import re

import numpy as np
import pytest

from offroad.main import main
from vehicle.logging.runtime_log import RuntimeLog, file_name_part

SEED = 3


def test_a_prefix_is_made_safe_and_an_unsafe_one_refused(tmp_path):
    assert file_name_part("demo_dem:hills.npy") == "demo_dem_hills.npy"
    assert file_name_part("collect_007_dem:my hills (2).asc") == "collect_007_dem_my_hills_2_.asc"
    with pytest.raises(ValueError, match="prefix must be a non-empty file-name part .*no ':'.* got 'demo_dem:a'"):
        RuntimeLog(tmp_path, prefix="demo_dem:a", fsync=False)
    assert not any(tmp_path.iterdir())  # refused before any file


def test_demo_on_a_dem_writes_names_without_a_colon(tmp_path, capsys):
    # A gentle plane z = 0.02·x on a 2 m grid of 60 × 60 samples (118 m), with noise from a seeded generator.
    x = np.arange(60) * 2.0
    heights = np.tile(0.02 * x, (60, 1)) + np.random.default_rng(SEED).normal(0.0, 0.01, (60, 60))
    dem = tmp_path / "hills.npz"
    np.savez(dem, elevation=heights, cellsize=2.0)
    config = tmp_path / "small.toml"
    config.write_text(f"seed = {SEED}\n\n[terrain]\nextent_m = 100.0\n\n[lidar]\nazimuth_steps = 512\n")
    out = tmp_path / "logs"
    # one simulated second: the goal is not reached, so the exit status is 1 (goal missed), not 2 (an error)
    assert main(["demo", "--scenario", str(dem), "--config", str(config), "--max-time", "1",
                 "--planner", "route", "--origin", "31.0,35.0", "--out", str(out), "--no-progress"]) == 1
    printed = capsys.readouterr().out
    assert "dem:hills.npz (route): goal NOT reached" in printed  # the scenario keeps its name in the summary
    names = sorted(p.name for p in out.iterdir())
    assert len(names) == 2 and not [n for n in names if ":" in n], names
    png, log = names  # "…_<stamp>.png" sorts before "…_<stamp>_000.mcap"
    stamp = r"\d{8}T\d{6}"
    assert re.fullmatch(rf"demo_dem_hills\.npz_{stamp}_000\.mcap", log), names
    assert re.fullmatch(rf"demo_dem_hills\.npz_{stamp}\.png", png), names
    assert main(["log", "info", str(out / log)]) == 0
    assert "complete (closed by its writer, with summary)" in capsys.readouterr().out
