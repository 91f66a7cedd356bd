"""`offroad run` start-up: seconds from the process's start to READY and to its first control cycle.

Each run is a fresh `offroad run` process on deploy/config.example.toml as deployed — the primitive
planner behind the CNN-LSTM and the weight learner, the Velodyne UDP source, the control socket — but on a
python-can virtual bus, with a short route and its log in a temporary directory, for ``--duration``
seconds; the figures are its summary's ``ready_s`` and ``first_cycle_s`` (READY to systemd; the first
cycle's frames sent), counted from the process's start, so the interpreter and the imports are in them.
Peer, in the same run: the same start without the behaviour clusters' stored farthest-point orders
(planning/clusters/segment_orders.py), which then computes them, as every start did before they were
stored. Target: READY ≤ 3 s.

    python bench/bench_start.py [--runs 5] [--peer-runs 1] [--duration 2]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "deploy" / "config.example.toml"
# The peer: the package's stored orders hidden, so the warm-up computes them (no cache directory is set).
WITHOUT_STORED_ORDERS = ("import sys, planning.clusters.behaviour_clusters as b; b.SHIPPED_DIR = None; "
                         "from offroad.main import main; sys.exit(main(sys.argv[1:]))")


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"no TOML for {v!r}")


def _toml(table: dict, prefix: str = "") -> str:
    scalars = [f"{k} = {_toml_value(v)}" for k, v in table.items() if not isinstance(v, dict)]
    out = ([f"[{prefix}]"] if prefix and scalars else []) + scalars
    for k, v in table.items():
        if isinstance(v, dict):
            out.append(_toml(v, f"{prefix}.{k}" if prefix else k))
    return "\n".join(out)


def bench_config(tmp: Path) -> Path:
    """The example deployment on a virtual bus, with a ~110 m route, its log, socket and lidar port here."""
    cfg = tomllib.loads(EXAMPLE.read_text())
    route = tmp / "route.csv"
    route.write_text("lat,lon\n36.0,-115.0\n36.0005,-115.0\n36.001,-115.0005\n")
    cfg["can"].update(interface="virtual", channel=f"bench-start-{time.monotonic_ns()}")
    cfg["route"]["file"] = str(route)
    cfg["lidar"].update(host="127.0.0.1", port=0)
    cfg["control"]["socket"] = str(tmp / "control.sock")
    cfg["log"]["directory"] = str(tmp / "logs")
    path = tmp / "config.toml"
    path.write_text(_toml(cfg) + "\n")
    return path


def one_start(config: Path, duration_s: float, tmp: Path, peer: bool) -> tuple[float, float, float]:
    """(ready_s, first_cycle_s, wall seconds of the whole process) of one `offroad run`."""
    summary = tmp / "summary.json"
    summary.unlink(missing_ok=True)
    argv = ["run", "--config", str(config), "--duration", str(duration_s), "--summary", str(summary)]
    cmd = [sys.executable, "-c", WITHOUT_STORED_ORDERS, *argv] if peer else [sys.executable, "-m", "offroad.main", *argv]
    t0 = time.monotonic()
    done = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True)
    wall = time.monotonic() - t0
    if done.returncode != 0:
        raise SystemExit(f"offroad run failed ({done.returncode}):\n{done.stderr[-2000:]}")
    s = json.loads(summary.read_text())
    return float(s["ready_s"]), float(s["first_cycle_s"]), wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="starts as shipped (median reported)")
    ap.add_argument("--peer-runs", type=int, default=1, help="starts computing the orders (0: none)")
    ap.add_argument("--duration", type=float, default=2.0, help="seconds each run cycles after READY")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        config = bench_config(tmp)
        for name, runs, peer in (("as shipped", args.runs, False), ("orders computed (peer)", args.peer_runs, True)):
            if runs > 0:
                rows.append((name, np.array([one_start(config, args.duration, tmp, peer) for _ in range(runs)])))
    print(f"offroad run on deploy/config.example.toml (virtual bus), seconds from the process's start; "
          f"median of the runs [min … max]")
    print(f"{'start':24s} {'runs':>4s} {'READY':>22s} {'first cycle':>22s} {'process wall':>13s}")
    for name, r in rows:
        ready, first, wall = r[:, 0], r[:, 1], r[:, 2]
        print(f"{name:24s} {len(r):4d} {np.median(ready):6.2f} [{ready.min():5.2f} … {ready.max():5.2f}] "
              f"{np.median(first):6.2f} [{first.min():5.2f} … {first.max():5.2f}] {np.median(wall):13.2f}")
    if len(rows) == 2:
        print(f"READY: peer / shipped {np.median(rows[1][1][:, 0]) / np.median(rows[0][1][:, 0]):.1f}×")


if __name__ == "__main__":
    main()
