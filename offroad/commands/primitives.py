"""`offroad primitives build --vehicle tracked|wheeled [--out PATH] [--workers N]`: solve the behaviour-primitive
library (paper §4.3.1) and write it (default: the file shipped with the package, then its behaviour clusters'
farthest-point orders too). `offroad primitives segments --vehicle V [--library PATH] [--out DIR]`: compute
the orders of a library's clusters with the planner's configuration and write them (default: for the shipped
library, into the package — planning/clusters/segment_orders.py), so a start takes them instead of ~10 s.

Neither writes over an existing file without --force (the shipped files included: rebuilding them is
`--force`), and both write through a temporary name renamed into place (foundation/output_file.py).

Exit status of build: 0 when every posed problem is feasible or reported infeasible; 1 when a solved primitive
failed its CVODES verification (it is masked out of the written library, but it is a defect to look at).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from offroad.commands.ray_option import add_ray_option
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
    add_ray_option(b)
    b.add_argument("--force", action="store_true",
                   help="replace the library file (and, for the shipped one, its orders) if it exists")
    b.add_argument("--no-progress", action="store_true", help="no progress bar")
    g = sub.add_parser("segments", help="store the farthest-point orders of a library's behaviour clusters",
                       description="compute the farthest-point orders of a library's behaviour clusters (the "
                                   "planner's configuration) and store them, so a start does not compute them")
    g.add_argument("--vehicle", choices=VEHICLE_NAMES, required=True, help="vehicle model")
    g.add_argument("--library", type=Path, default=None, help="library file (default: the shipped one)")
    g.add_argument("--out", type=Path, default=None,
                   help="directory to write to (default: the package's planning/clusters/data, for the shipped "
                        "library; else the cache directory, OFFROAD_CACHE_DIR)")
    g.add_argument("--force", action="store_true", help="replace the orders file if it exists")


def run(args: argparse.Namespace) -> int:
    if args.primitives_command == "segments":
        return _segments(args)
    if args.primitives_command != "build":
        raise ValueError(f"unknown primitives subcommand {args.primitives_command!r}")
    if args.workers < 1:
        raise ValueError(f"--workers must be ≥ 1, got {args.workers}")
    from foundation.output_file import check_output
    from lab.primitive_build.build import build_library  # casadi loads only when a build runs
    from planning.primitives.library import default_library_path, library_file

    out = check_output(library_file(args.out if args.out is not None else default_library_path(args.vehicle)),
                       force=args.force)  # before the solve, not after it
    library, report = build_library(args.vehicle, workers=args.workers, progress=not args.no_progress,
                                    ray_address=args.ray)
    library.save(out)
    print(report.summary())
    print(f"wrote {out} ({library.size} entries, {int(library.feasible.sum())} feasible)")
    if args.out is None:  # the shipped library: its clusters' orders ship with it
        print(f"wrote {_store_orders(library, shipped=True, force=args.force)}")
    return 1 if report.unverified else 0


def _segments(args: argparse.Namespace) -> int:
    from planning.clusters.segment_orders import cache_directory
    from planning.primitives.library import PrimitiveLibrary, default_library_path

    shipped = args.library is None and args.out is None  # into the package, beside the shipped library
    out = args.out if args.out is not None or shipped else cache_directory()
    if out is None and not shipped:
        raise ValueError("--out: where to write the orders of a library that is not the shipped one "
                         "(or set OFFROAD_CACHE_DIR)")
    source = args.library or default_library_path(args.vehicle)
    library = PrimitiveLibrary.load(source, vehicle=args.vehicle)
    print(f"wrote {_store_orders(library, shipped=shipped, directory=out, force=args.force, source=source)}")
    return 0


def _store_orders(library, shipped: bool, directory: Path | None = None, force: bool = False,
                  source: Path | None = None) -> Path:
    """The farthest-point orders of ``library``'s clusters (the planner's configuration), computed and written
    to ``directory`` (None: the package's); ``shipped``: replacing the package's older files of this vehicle.
    An existing orders file of this library is refused without ``force`` (before the computation), as is
    the library file ``source`` itself."""
    from foundation.output_file import check_output
    from planning.clusters import BehaviourClusters
    from planning.clusters.segment_orders import SHIPPED_DIR, orders_file, orders_key, save_orders
    from planning.primitive_planner import PLANNER_CLUSTERS

    directory = SHIPPED_DIR if directory is None else directory
    key = orders_key(library, PLANNER_CLUSTERS)
    path = check_output(orders_file(directory, library.vehicle, key), [source], force, option="the orders file")
    clusters = BehaviourClusters(library, PLANNER_CLUSTERS)
    clusters.warm_up()
    if shipped:
        for old in Path(directory).glob(f"{library.vehicle}-*.npz"):
            if old != path:
                old.unlink()
    return save_orders(path, key, clusters.selection_orders())
