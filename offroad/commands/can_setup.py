"""`offroad can-setup --config FILE [--print]`: bring the configured CAN link up (``[can] channel``,
``bitrate``, ``restart_ms``; vehicle/service/can_link.py) — the unit's ExecStartPre, run as root, so the
bitrate and the interface live in the configuration alone. ``--print`` prints the commands instead;
``--channel`` (the unit's instance) must name the configured link.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, required=True, help="the deployment configuration ([can])")
    p.add_argument("--print", action="store_true", help="print the commands, run nothing")
    p.add_argument("--kind", choices=("can", "vcan"), help="the link's kind (default: as the kernel reports it)")
    p.add_argument("--channel", help="the link the unit was started for (offroad-pilot@CHANNEL): refused unless "
                                     "it is [can] channel")


def run(args: argparse.Namespace) -> int:
    from foundation.config import load_config
    from vehicle.runtime.runtime_config import RuntimeConfig
    from vehicle.service.can_link import bring_up, check_unit_channel, link_kind, setup_commands

    can = load_config(args.config, RuntimeConfig).can
    check_unit_channel(can.channel, args.channel, str(args.config))
    if can.interface != "socketcan":
        print(f"offroad can-setup: [can] interface {can.interface!r} has no link to bring up")
        return 0
    kind = args.kind or link_kind(can.channel)
    if kind is None:
        raise ValueError(f"no network link {can.channel!r} ([can] channel): is the adapter connected?")
    if kind not in ("can", "vcan"):
        raise ValueError(f"link {can.channel!r} is a {kind!r} link, not a CAN adapter ([can] channel)")
    if args.print:
        for argv, may_fail in setup_commands(can.channel, can.bitrate, can.restart_ms, kind):
            print(" ".join(argv) + ("    # may fail: the link may be down already" if may_fail else ""))
        return 0
    for line in bring_up(can.channel, can.bitrate, can.restart_ms, kind):
        print(f"offroad can-setup: {line}")
    return 0
