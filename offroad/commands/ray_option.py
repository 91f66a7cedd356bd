"""`--ray ADDRESS`, shared by the sweeps (collect, dataset build, primitives build, the eval sweeps): where
their tasks run (lab/cluster). An address that is neither 'local', 'auto' nor HOST:PORT is a usage error
naming --ray before any work starts (Ray itself would say "Invalid address format" once the sweep began)."""

from __future__ import annotations

import argparse
import re

RAY_HELP = ("run the tasks on Ray: 'local' starts Ray on this machine with --jobs CPUs, HOST:PORT joins that "
            "cluster (its head's `ray start --head --port PORT`; 'auto': the one started on this machine; outputs "
            "go to --out, which every node must share). Default: a process pool here, --jobs at a time")
HOST_PORT = re.compile(r"(?:ray://)?(?P<host>[A-Za-z0-9.\-\[\]:]*[A-Za-z0-9\]]):(?P<port>\d{1,5})")


def ray_address(text: str) -> str:
    """'local', 'auto' or [ray://]HOST:PORT with a port of 1..65535; else argparse's error for --ray."""
    if text in ("local", "auto"):
        return text
    m = HOST_PORT.fullmatch(text)
    if m is None or not 1 <= int(m["port"]) <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} is not 'local', 'auto' or HOST:PORT (a port of 1 to 65535)")
    return text


def add_ray_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--ray", metavar="ADDRESS", type=ray_address, default=None, help=RAY_HELP)
