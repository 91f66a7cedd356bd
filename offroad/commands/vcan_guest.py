"""`offroad vcan-guest [--mem MB] [--timeout S] [--link NAME…] -- COMMAND…`: run a command inside a user-mode
Linux guest with SocketCAN and vcan links up (lab/vcan/uml_guest.py), in this directory with this environment;
its exit status is the command's. For a machine whose own kernel has no CAN (``socket(AF_CAN)`` fails)."""

from __future__ import annotations

import argparse
import os

from offroad.arg_types import positive_float, positive_int


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--mem", type=positive_int, default=1024, help="guest memory in MiB (1024–2048 work; 3072 aborted)")
    p.add_argument("--timeout", type=positive_float, default=600.0, help="stop the command after this many seconds")
    p.add_argument("--link", action="append", default=None, help="vcan links to bring up (default: vcan0)")
    p.add_argument("command", nargs=argparse.REMAINDER, help="-- then the command and its arguments")


def run(args: argparse.Namespace) -> int:
    from lab.vcan.uml_guest import guest_unavailable, run_in_guest

    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        raise ValueError("no command: offroad vcan-guest -- COMMAND [ARGS…]")
    if not 256 <= args.mem <= 2048:
        raise ValueError(f"--mem {args.mem}: 256 to 2048 MiB (3072 aborted on these machines)")
    reason = guest_unavailable()
    if reason is not None:
        raise OSError(f"no user-mode Linux guest here: {reason}")
    result = run_in_guest(command, cwd=os.getcwd(), timeout_s=args.timeout, mem_mb=args.mem,
                          links=tuple(args.link or ("vcan0",)))
    print(result.output, end="")
    if result.returncode == 125:
        print(result.boot_log[-3000:])
    return result.returncode
