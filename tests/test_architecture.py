"""The layers of the house hold: the import contracts of pyproject.toml pass, and the onboard stack starts
without the offline libraries.

Layers, bottom up: foundation -> can_dbc -> perception -> planning -> vehicle -> sim_bridge -> lab -> offroad.
`lint-imports` (import-linter) reads every import, function-level ones included."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_import_contracts_are_kept():
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent)) or shutil.which("lint-imports")
    assert exe is not None, "import-linter is part of the test extra: pip install -e '.[test]'"
    out = subprocess.run([exe, "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    # two contracts (the layers, the onboard packages' forbidden imports), both kept, none broken
    assert "Contracts: 2 kept, 0 broken." in out.stdout, out.stdout


def test_the_onboard_controller_loads_without_the_offline_libraries():
    code = ("import sys; import offroad.commands.run, vehicle.runtime.build, planning.human_like_planner, "
            "planning.prediction.streaming_predictor, perception.map_builder; "
            "loaded = sorted(m for m in ('torch', 'pybullet', 'casadi', 'matplotlib', 'tqdm', 'onnx', 'lab', 'sim_bridge') "
            "if m in sys.modules); print(loaded)")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"  # none of the eight is imported by the onboard path
