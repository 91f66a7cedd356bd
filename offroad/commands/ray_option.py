"""`--ray ADDRESS`, shared by the sweeps (collect, dataset build, eval closedloop): where their tasks run (lab/cluster)."""

from __future__ import annotations

import argparse

RAY_HELP = ("run the tasks on Ray: 'local' starts Ray on this machine with --jobs CPUs, HOST:PORT joins that "
            "cluster (its head's `ray start --head --port PORT`; outputs go to --out, which every node must share). "
            "Default: a process pool here, --jobs at a time")


def add_ray_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--ray", metavar="ADDRESS", default=None, help=RAY_HELP)
