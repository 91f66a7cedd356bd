"""Throughput of the offline steps on 1 and 2 workers: collection (driving minutes recorded per wall
minute) on the process pool and on Ray's local mode, and training (samples per second) on 1 and 2
torchrun processes (gloo, DistributedDataParallel), each in the same run so the figures compare.

Collection: `offroad collect --scenarios base ramp` on 100 m worlds (64 x 256 LiDAR), runs of ``--run-seconds``
(6 s by default), 2 runs per worker, whole command timed (process starts, terrain, Ray's start included): with
short runs the start-up costs dominate, so long runs measure the steady rate.
Training: a seeded synthetic dataset (2 runs x 120 frames, 64 x 64 maps, T = 2, H = 4; 218 training
samples), the CNN-LSTM at width 8, one thread a process, 3 epochs; samples/s per epoch (training plus
the validation pass each process makes) — p50 and the slowest epoch.
Dataset building: `offroad dataset build` of a collection (``--logs DIR``, or two 12 s drives, base and
ramp, collected first) with ``--jobs`` 1 (in process) and 2 (the pool), and on Ray's local mode; samples written per
second of the whole command (process starts, the cluster library's load, Ray's start included).

    python bench/bench_cluster.py [--skip-collect] [--skip-train] [--skip-dataset] [--logs DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SIM = "[terrain]\nextent_m = 100.0\n[lidar]\nazimuth_steps = 256\n"
TRAIN = ("model = \"cnn_lstm\"\nwidth = 8\nfeature_dim = 32\nlstm_hidden = 32\nepochs = 3\npatience = 10\n"
         "chunk_len = 8\nchunks_per_batch = 4\nnormalisation_frames = 16\nthreads = 1\n")


def env() -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1", "RAY_USAGE_STATS_ENABLED": "0"}


def collect(root: Path, workers: int, ray: bool, run_s: float = 6.0) -> tuple[float, float, int]:
    """(driving minutes, wall minutes, runs) of one collection of 2 runs of ``run_s`` per worker, ``workers`` at
    once."""
    sim = root / "sim.toml"
    sim.write_text(SIM)
    out = root / f"collect_{workers}_{'ray' if ray else 'pool'}"
    cmd = [sys.executable, "-m", "offroad.main", "collect", "--scenarios", "base", "ramp",
           "--minutes", f"{2 * run_s * workers / 60 - 1e-3:g}", "--max-run-time", f"{run_s:g}", "--out", str(out), "--config", str(sim),
           "--jobs", str(workers), "--no-progress"] + (["--ray", "local"] if ray else [])
    t = time.monotonic()
    subprocess.run(cmd, env=env(), check=True, capture_output=True, cwd=root)
    wall = time.monotonic() - t
    index = json.loads((out / "collection.json").read_text())
    return index["seconds"] / 60, wall / 60, len(index["runs"])


def dataset_logs(root: Path) -> Path:
    """Two 12 s drives (base, ramp) on 100 m worlds, collected on two workers."""
    sim = root / "sim.toml"
    sim.write_text(SIM)
    out = root / "dataset_logs"
    subprocess.run([sys.executable, "-m", "offroad.main", "collect", "--scenarios", "base", "ramp", "--minutes", "0.3",
                    "--max-run-time", "12", "--out", str(out), "--config", str(sim), "--jobs", "2", "--no-progress"],
                   env=env(), check=True, capture_output=True, cwd=root)
    return out


def build(root: Path, logs: Path, workers: int, ray: bool) -> tuple[int, int, float]:
    """(runs, samples, wall seconds) of one dataset build with ``workers`` at once."""
    out = root / f"dataset_{workers}_{'ray' if ray else 'pool'}"
    cmd = [sys.executable, "-m", "offroad.main", "dataset", "build", str(logs), "--out", str(out), "--block-s", "10",
           "--validation-fraction", "0.5", "--split-by", "collection", "--jobs", str(workers), "--no-progress",
           "--force"] + (["--ray", "local"] if ray else [])
    t = time.monotonic()
    subprocess.run(cmd, env=env(), check=True, capture_output=True, cwd=root)
    wall = time.monotonic() - t
    m = json.loads((out / "manifest.json").read_text())
    return len(m["runs"]), m["samples"]["train"] + m["samples"]["validation"], wall


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def train(root: Path, ds: Path, processes: int) -> list[float]:
    """Samples per second of each epoch with ``processes`` torchrun processes."""
    config = root / "train.toml"
    config.write_text(TRAIN)
    out = root / f"train_{processes}"
    args = ["train", str(ds), "--out", str(out), "--config", str(config), "--no-progress"]
    launcher = ["-m", "torch.distributed.run", "--nnodes", "1", "--nproc-per-node", str(processes),
                "--master-addr", "127.0.0.1", "--master-port", str(free_port())] if processes > 1 else []
    subprocess.run([sys.executable, *launcher, "-m", "offroad.main", *args], env=env(), check=True,
                   capture_output=True, cwd=root)
    samples = json.loads((out / "metrics.json").read_text())["train_samples"]
    return [samples / e["seconds"] for e in json.loads((out / "history.json").read_text())]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--skip-collect", action="store_true")
    p.add_argument("--skip-train", action="store_true")
    p.add_argument("--skip-dataset", action="store_true")
    p.add_argument("--logs", type=Path, help="the collection to build datasets from (default: two 12 s drives)")
    p.add_argument("--run-seconds", type=float, default=6.0, help="each collected run's length (default 6 s)")
    a = p.parse_args()
    print(f"{os.cpu_count()} CPU cores, load average {os.getloadavg()[0]:.1f} at the start (other work shares them)")
    with tempfile.TemporaryDirectory(prefix="bench-cluster-") as tmp:
        root = Path(tmp)
        if not a.skip_collect:
            print("collection (driving min per wall min; whole command):")
            base = None
            for workers, ray in ((1, False), (2, False), (1, True), (2, True)):
                driven, wall, runs = collect(root, workers, ray, a.run_seconds)
                rate = driven / wall
                base = rate if (workers, ray) == (1, False) else base
                print(f"  {'ray local' if ray else 'pool':9s} {workers} worker(s): {runs} runs, {driven * 60:.0f} s "
                      f"driven in {wall * 60:.0f} s wall: {rate:.3f} min/min ({rate / base:.2f}x the pool's 1)")
        if not a.skip_dataset:
            logs = a.logs.resolve() if a.logs else dataset_logs(root)
            print(f"dataset building (samples/s; whole command; load average {os.getloadavg()[0]:.1f}):")
            base = None
            for workers, ray in ((1, False), (2, False), (1, True), (2, True)):
                runs, samples, wall = build(root, logs, workers, ray)
                rate = samples / wall
                base = rate if (workers, ray) == (1, False) else base
                label = 'ray local' if ray else ('in process' if workers == 1 else 'pool')
                print(f"  {label:10s} {workers} worker(s): {runs} runs, {samples} samples in "
                      f"{wall:.1f} s wall: {rate:.1f} samples/s ({rate / base:.2f}x the pool's 1)")
        if not a.skip_train:
            sys.path.insert(0, str(ROOT))
            from tests.cluster.tiny_dataset import write_tiny_dataset

            ds = write_tiny_dataset(root / "ds", frames=120, train_frames=110)
            print("training (samples/s per epoch, training + validation pass):")
            one = None
            for processes in (1, 2):
                rates = train(root, ds, processes)
                p50 = statistics.median(rates)
                one = p50 if processes == 1 else one
                print(f"  {processes} process(es): p50 {p50:.1f}, slowest epoch {min(rates):.1f} samples/s "
                      f"({p50 / one:.2f}x one process)")


if __name__ == "__main__":
    main()
