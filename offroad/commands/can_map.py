"""`offroad can-map --config FILE`: check the vehicle's CAN protocol (``[can] dbc``, ``[can] signal_map``)
against the controller and the vehicle's limits, and print what goes where — the same checks `offroad run`
makes before anything moves (can_dbc/vehicle_protocol.py). Exit 0 when it fits, 2 naming what does not.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, required=True, help="the deployment configuration ([can], [vehicle], [nmea])")


def run(args: argparse.Namespace) -> int:
    from foundation.config import load_config
    from vehicle.runtime.build import vehicle_protocol
    from vehicle.runtime.controller import check_feedback_coverage
    from vehicle.runtime.runtime_config import RuntimeConfig

    cfg = load_config(args.config, RuntimeConfig)
    protocol = vehicle_protocol(cfg)
    check_feedback_coverage(protocol.provides, cfg.nmea is not None)
    print(f"offroad can-map: {', '.join(protocol.sources)} through {cfg.can.signal_map or 'the built-in map'} "
          f"fits (-> sent, <- received):")
    for line in protocol.describe():
        print(f"  {line}")
    unmapped = [m.name for m in protocol.controller_db.messages if m.name not in protocol.provides]
    if unmapped:
        print(f"  not on this vehicle: {', '.join(unmapped)}" + (" (GNSS from [nmea])" if cfg.nmea is not None else ""))
    sent = ", ".join(f"0x{i:X}{' (29-bit)' if ext else ''}" for i, ext in sorted(protocol.sent_frames()))
    print(f"  the controller sends only: {sent}")
    return 0
