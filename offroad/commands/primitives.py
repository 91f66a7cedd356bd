"""`offroad primitives build --vehicle tracked|wheeled [--out PATH] [--workers N]`: solve the behaviour-primitive
library (paper §4.3.1) and write it (default: the file shipped with the package).

Exit status: 0 when every posed problem is feasible or reported infeasible; 1 when a solved primitive failed
its CVODES verification (it is masked out of the written library, but it is a defect to look at).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from planning.primitives.config import VEHICLE_NAMES


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="primitives_command", metavar="SUBCOMMAND")
    sub.required = True
    b = sub.add_parser("build", help="solve the library with IPOPT, verify with CVODES, write it",
                       description="solve the library with IPOPT, verify with CVODES, write it")
    b.add_argument("--vehicle", choices=VEHICLE_NAMES, required=True, help="vehicle model")
    b.add_argument("--out", type=Path, default=None,
                   help="library file to write (default: planning/primitives/data/<vehicle>.npz)")
    b.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    b.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    if args.primitives_command != "build":
        raise ValueError(f"unknown primitives subcommand {args.primitives_command!r}")
    if args.workers < 1:
        raise ValueError(f"--workers must be ≥ 1, got {args.workers}")
    from lab.primitive_build.build import build_library  # casadi loads only when a build runs
    from planning.primitives.library import default_library_path

    library, report = build_library(args.vehicle, workers=args.workers, progress=not args.no_progress)
    out = library.save(args.out if args.out is not None else default_library_path(args.vehicle))
    print(report.summary())
    print(f"wrote {out} ({library.size} entries, {int(library.feasible.sum())} feasible)")
    return 1 if report.unverified else 0
