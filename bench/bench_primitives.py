"""Behaviour-primitive library: build time per primitive (IPOPT solve + CVODES verification, p50/p99, split
into feasible problems and those IPOPT declares infeasible), the whole build's wall time on the given
workers, and the load time of the shipped library file (p50/p99; target < 100 ms). The build runs in
memory and is compared with the shipped file (it must be identical: the build is deterministic).

    python bench/bench_primitives.py [--vehicle tracked|wheeled|both] [--workers 2] [--load-repeats 50]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from lab.primitive_build.build import FEASIBLE, build_library
from planning.primitives.library import PrimitiveLibrary, default_library_path


def _pct(ms: np.ndarray) -> str:
    if len(ms) == 0:
        return "n = 0"
    return f"p50 {np.percentile(ms, 50):7.1f} ms  p99 {np.percentile(ms, 99):7.1f} ms  (n = {len(ms)})"


def bench_load(vehicle: str, repeats: int) -> np.ndarray:
    path = default_library_path(vehicle)
    PrimitiveLibrary.load(path, vehicle=vehicle)  # warm the import and the page cache
    out = np.empty(repeats)
    for k in range(repeats):
        t0 = time.perf_counter()
        PrimitiveLibrary.load(path, vehicle=vehicle)
        out[k] = (time.perf_counter() - t0) * 1e3
    return out


def bench_build(vehicle: str, workers: int) -> None:
    library, report = build_library(vehicle, workers=workers, progress=False)
    posed = [o for o in report.outcomes if o.solver_status != "not posed"]
    ok = np.array([o.solve_time_s for o in posed if o.status == FEASIBLE]) * 1e3
    failed = np.array([o.solve_time_s for o in posed if o.status != FEASIBLE]) * 1e3
    print(f"  build: {len(report.outcomes)} problems, {report.feasible_count} feasible, "
          f"{len(report.infeasible)} infeasible, {len(report.unverified)} unverified, "
          f"{report.wall_time_s:.1f} s wall on {workers} worker(s)")
    print(f"  per primitive, feasible:            {_pct(ok)}")
    print(f"  per primitive, IPOPT infeasible:    {_pct(failed)}")
    shipped = PrimitiveLibrary.load(default_library_path(vehicle), vehicle=vehicle)
    same = all(np.array_equal(getattr(library, n), getattr(shipped, n), equal_nan=True)
               for n in ("states", "controls", "feasible", "start_bin", "end_bin", "behaviour"))
    print(f"  identical to the shipped library: {'yes' if same else 'NO'}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", choices=("tracked", "wheeled", "both"), default="both")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--load-repeats", type=int, default=50)
    ap.add_argument("--no-build", action="store_true", help="only the load time")
    args = ap.parse_args()
    for vehicle in ("tracked", "wheeled") if args.vehicle == "both" else (args.vehicle,):
        print(f"{vehicle}:")
        print(f"  load {default_library_path(vehicle).name}: {_pct(bench_load(vehicle, args.load_repeats))}")
        if not args.no_build:
            bench_build(vehicle, args.workers)


if __name__ == "__main__":
    main()
