"""`offroad service-report --unit UNIT --config FILE --out DIR [--stopped]`: what a failed controller left
behind, in one file — the unit's ``ExecStopPost=`` (``--stopped``: every stop that was not a success, a
watchdog kill that ``Restart=`` then restarts included) and its ``OnFailure=`` hook
(deploy/offroad-pilot-failed@.service: the unit failed for good — systemd starts it only then, not between
restarts, measured with systemd 252 in tests/test_systemd_guest.py).

A field team finds a stopped vehicle and a service that crashed, was killed by its watchdog, or hit its
start limit. The report holds what systemd says of the unit (``systemctl show``: result, exit code and
status, restarts, when it last became active; under ``--stopped`` what systemd hands ``ExecStopPost=``:
``$SERVICE_RESULT``, ``$EXIT_CODE``, ``$EXIT_STATUS``) and the state of the newest MCAP log in ``[log] directory``
(`offroad log info`'s reading: messages, duration, whether it was closed or cut short), written as JSON
to ``DIR/<unit>-<UTC time>.json`` through a temporary name (never over an existing report), and one line
to the journal. Where systemd cannot be asked (no systemctl, not booted with systemd) the report says so
and is still written.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import time
from pathlib import Path

SHOWN = ("Result", "ExecMainCode", "ExecMainStatus", "NRestarts", "ActiveEnterTimestamp", "InactiveEnterTimestamp")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--unit", required=True,
                   help="the failed unit (the hook's instance, %%i: offroad-pilot@can0.service)")
    p.add_argument("--config", type=Path, required=True, help="the service's configuration ([log] directory)")
    p.add_argument("--out", type=Path, required=True, help="the directory the report goes to (made if missing)")
    p.add_argument("--stopped", action="store_true",
                   help="as the unit's ExecStopPost=: report the stop systemd describes in $SERVICE_RESULT, "
                        "$EXIT_CODE, $EXIT_STATUS; nothing for a stop that was a success")


def run(args: argparse.Namespace) -> int:
    log_dir = log_directory(args.config)
    if args.stopped:
        state = stop_state(os.environ)
        if state["Result"] == "success":
            return 0  # a stop asked for (SIGTERM from systemctl stop, the adapter gone): nothing to report
    else:
        state = unit_state(args.unit)
    report = {"unit": args.unit, "reported_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
              "systemd": state, "log": newest_log_state(log_dir)}
    path = write_report(args.out, args.unit, report)
    sd, log = report["systemd"], report["log"]
    print(f"offroad service-report: {args.unit} {sd.get('Result', sd.get('error', '?'))}; newest log "
          f"{log.get('file', '-')}: {log.get('state', log.get('error', '-'))}; report {path}", flush=True)
    return 0


DEFAULT_LOG_DIRECTORY = "/var/log/offroad-pilot"  # [log] directory's default (vehicle/logging/runtime_log.py)


def log_directory(config: Path) -> Path:
    """``[log] directory`` of the service's configuration, read with tomllib alone: the report runs as the unit's
    ExecStopPost=, within its stop timeout, where loading and validating the whole configuration (its models
    import the planner's libraries: 2 s here, ~10 s in the SocketCAN guest) is time it does not have. The
    file is the one the service started with, validated then."""
    import tomllib

    try:
        with open(config, "rb") as f:
            data = tomllib.load(f)
    except FileNotFoundError:
        raise ValueError(f"{config}: no such configuration file") from None
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ValueError(f"{config}: cannot be read as TOML ({exc})") from None
    directory = data.get("log", {}).get("directory", DEFAULT_LOG_DIRECTORY) if isinstance(data.get("log", {}), dict) \
        else DEFAULT_LOG_DIRECTORY
    if not isinstance(directory, str) or not directory:
        raise ValueError(f"{config}: [log] directory must be a path, got {directory!r}")
    return Path(directory)


def stop_state(environ) -> dict:
    """What systemd tells ``ExecStopPost=`` of the stop; ValueError naming the variable where it is not set
    (the command run by hand, not by the unit)."""
    if "SERVICE_RESULT" not in environ:
        raise ValueError("--stopped: no $SERVICE_RESULT in the environment (systemd sets it for ExecStopPost=)")
    return {"source": "ExecStopPost", "Result": environ["SERVICE_RESULT"],
            "ExitCode": environ.get("EXIT_CODE", ""), "ExitStatus": environ.get("EXIT_STATUS", "")}


def unit_state(unit: str) -> dict:
    """``systemctl show UNIT`` for the fields in SHOWN, or ``{"error": why}`` where systemd cannot be asked."""
    systemctl = shutil.which("systemctl")
    if systemctl is None:
        return {"error": "no systemctl on this machine"}
    r = subprocess.run([systemctl, "show", unit, *(f"--property={p}" for p in SHOWN)],
                       capture_output=True, text=True, timeout=30)
    if r.returncode != 0:
        return {"error": f"systemctl show {unit}: {(r.stderr or r.stdout).strip() or f'exit {r.returncode}'}"}
    return dict(line.split("=", 1) for line in r.stdout.splitlines() if "=" in line)


def newest_log_state(log_dir: Path) -> dict:
    """The newest ``*.mcap`` of ``log_dir`` as `offroad log info` reads it, or ``{"error": why}``."""
    from foundation.mcap.log_scan import scan_log
    from offroad.commands.log import state_words

    try:
        logs = sorted(log_dir.glob("*.mcap"), key=lambda p: p.stat().st_mtime)
    except OSError as exc:
        return {"error": f"{log_dir}: {exc.strerror}"}
    if not logs:
        return {"error": f"no MCAP log in {log_dir}"}
    scan = scan_log(logs[-1])
    return {"file": str(logs[-1]), "size_bytes": scan.size_bytes, "messages": scan.message_count,
            "duration_s": scan.duration_s, "state": state_words(scan), "truncated": scan.truncated}


def write_report(out_dir: Path, unit: str, report: dict) -> Path:
    """``out_dir/<unit>-<UTC>.json`` written whole under a temporary name, then linked into place: an
    existing report is never replaced (a second within the same second gets ``-1``, ``-2``…)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = f"{unit}-{time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())}"
    tmp = out_dir / f".{stem}.{os.getpid()}.tmp"
    tmp.write_text(json.dumps(report, indent=1))
    for n in range(100):
        path = out_dir / (f"{stem}.json" if n == 0 else f"{stem}-{n}.json")
        try:
            os.link(tmp, path)  # fails where the name exists: never over another report
        except FileExistsError:
            continue
        tmp.unlink()
        return path
    tmp.unlink()
    raise FileExistsError(f"{out_dir}: 100 reports named {stem}*.json already")
