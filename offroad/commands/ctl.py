"""`offroad ctl status|engage|disengage|reset [--socket PATH | --config FILE] [--json]`: talk to a running
`offroad run` over its control socket (vehicle/service/control_socket.py).

``engage`` engages only with every precondition met and says which failed otherwise; ``disengage`` soft-stops
to a standstill; ``reset`` leaves an ESTOP entered while driving, once its cause has cleared; ``status`` prints
the gate's state, the conditions that would refuse an engage now, the last events, and each thread's
scheduling. Exit status 0 when
the request was carried out, 1 when the gate refused it, 2 when no service answered.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from offroad.arg_types import positive_float

REQUESTS = ("status", "engage", "disengage", "reset")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("request", choices=REQUESTS)
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--socket", type=Path, help="the service's control socket")
    where.add_argument("--config", type=Path, help="the service's configuration ([control] socket)")
    p.add_argument("--timeout", type=positive_float, default=5.0, help="seconds to wait for the answer (default 5)")
    p.add_argument("--json", action="store_true", help="print the answer as JSON")


def run(args: argparse.Namespace) -> int:
    from vehicle.service.control_socket import ControlSocketError, send_request

    path = args.socket
    if path is None:
        from foundation.config import load_config
        from vehicle.runtime.runtime_config import RuntimeConfig

        path = load_config(args.config, RuntimeConfig).control.socket
        if path is None:
            raise ValueError(f"{args.config}: [control] socket is not set: the service has no control socket")
    try:
        answer = send_request(path, args.request, timeout_s=args.timeout)
    except ControlSocketError as exc:
        print(f"offroad ctl: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(answer, indent=1))
    else:
        status = answer.get("status") or {}
        print(f"{args.request}: {answer.get('outcome', '')}")
        print(f"gate {status.get('gate_state')}, drive mode {status.get('drive_mode')}, "
              f"faults {', '.join(status.get('faults') or []) or 'none'}")
        for e in status.get("events", [])[-5:] if args.request == "status" else []:
            print(f"  {e['t_ns'] / 1e9:10.2f} s  {e['name']}: {e['detail']}")
        if args.request == "status" and status.get("threads"):
            print("threads: " + ", ".join(f"{t['role']} {t['policy']} {t['priority']}"
                                          + (f" (refused: {t['refused']})" if t.get("refused") else "")
                                          for t in status["threads"]))
    return 0 if answer.get("ok") else 1
