"""`offroad log`: inspect a runtime MCAP log (``info``) or export its raw CAN frames (``export``).

Both read the file linearly (foundation.mcap.log_scan), so they work on a killed writer's file (no
summary, possibly truncated) as on a closed one. Errors name the file and go through `offroad`'s
error path (exit status 2). ``info --plot OUT.png`` also draws the log's track speeds (commanded and
measured) and its safety state over time (lab/plots/log_plot.py). Neither ``export`` nor ``--plot`` ever
writes over its input, nor over an existing file without ``--force``; each writes a temporary file beside
its output and renames it into place when complete (foundation/output_file.py).
"""

from __future__ import annotations

import argparse
import json
import sys
from datetime import datetime, timezone
from pathlib import Path

import can

from foundation.mcap.log_scan import NS_PER_S, LogScan, scan_log
from foundation.output_file import check_output, output_file
from vehicle.logging.can_channels import CAN_RX_TOPIC, CAN_TX_TOPIC, can_message_from_json

EXPORT_FORMATS = ("candump", "asc")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="log_command", metavar="ACTION")
    sub.required = True
    info = sub.add_parser("info", help="channels, counts, schemas, times and rates of a log file")
    info.add_argument("file", type=Path, help="a runtime log (.mcap), closed or left by a killed writer")
    info.add_argument("--plot", type=Path, metavar="OUT.png",
                      help="also write a picture of the log's track speeds (commanded, measured) and safety state over "
                           "time (never the input; an existing file only with --force)")
    info.add_argument("--force", action="store_true", help="replace the --plot file if it exists")
    info.set_defaults(_log_run=_run_info)
    export = sub.add_parser("export", help="write the raw CAN frames (rx and tx, in time order) as candump -L or ASC")
    export.add_argument("file", type=Path, help="a runtime log (.mcap)")
    export.add_argument("--format", required=True, choices=EXPORT_FORMATS,
                        help="candump: candump -L log (can.io.CanutilsLogWriter); asc: Vector ASC (can.ASCWriter)")
    export.add_argument("--out", required=True, type=Path,
                        help="output file (never the input; written under a temporary name, renamed when complete)")
    export.add_argument("--force", action="store_true", help="replace --out if it exists")
    export.set_defaults(_log_run=_run_export)


def run(args: argparse.Namespace) -> int:
    return args._log_run(args)


# ---------------------------------------------------------------------------- info
def _run_info(args: argparse.Namespace) -> int:
    if args.plot is not None:  # refused before the log is read
        check_output(args.plot, [args.file], args.force, option="--plot")
    scan = scan_log(args.file)
    print(format_info(scan))
    if args.plot is not None:
        from lab.plots.log_plot import log_series, plot_log_series

        series = log_series(args.file)
        plot_log_series(series, args.plot)
        print(f"plot:      {args.plot} ({len(series.commanded.t_s)} commands, {len(series.measured.t_s)} "
              f"measurements, {len(series.safety_t_s)} safety states)")
    return 0


def format_info(scan: LogScan) -> str:
    """The text `offroad log info` prints."""
    lines = [f"file:      {scan.path}", f"size:      {scan.size_bytes} bytes", f"library:   {scan.library or '-'}",
             f"state:     {state_words(scan)}", f"messages:  {scan.message_count}"]
    if scan.start_ns is not None:
        lines += [f"start:     {_time(scan, scan.start_ns)}", f"end:       {_time(scan, scan.end_ns)}",
                  f"duration:  {scan.duration_s:.3f} s"]
    else:
        lines += ["start:     -", "end:       -", "duration:  -"]
    for d in scan.damaged:
        lines.append(f"damaged:   {d}")
    if scan.lost_unknown_channel:
        lines.append(f"unread:    {scan.lost_unknown_channel} messages whose channel's record was in damaged bytes")
    lines.append(f"channels:  {len(scan.channels)}")
    width = max([len(c.topic) for c in scan.channels.values()] + [5])
    schema_width = max([len(c.schema_name) for c in scan.channels.values()] + [6])
    lines.append(f"  {'topic':<{width}}  {'count':>8}  {'rate_hz':>9}  {'encoding':<9} {'schema':<{schema_width}}")
    for c in scan.channels.values():
        rate = "-" if c.rate_hz is None else f"{c.rate_hz:.2f}"
        lines.append(f"  {c.topic:<{width}}  {c.count:>8}  {rate:>9}  {c.message_encoding:<9} "
                     f"{c.schema_name or '-':<{schema_width}}")
    return "\n".join(lines)


def state_words(scan: LogScan) -> str:
    """Whether the file was closed, ends between records, or was cut short — and whether bytes in it were
    damaged — in words."""
    damage = (f"; {len(scan.damaged)} damaged byte range{'s' if len(scan.damaged) != 1 else ''} skipped, the "
              f"records after read" if scan.damaged else "")
    return _ending(scan) + damage


def _ending(scan: LogScan) -> str:
    if scan.truncated:
        return f"truncated: the writer stopped mid-write; read up to the last complete record ({scan.truncated})"
    if scan.has_summary:
        return "complete (closed by its writer, with summary)"
    if scan.has_footer:
        return "complete without summary (writer did not close: read by scanning)"
    return "no footer: file ends at a record boundary (read by scanning)"


def _time(scan: LogScan, log_ns: int) -> str:
    text = f"{log_ns / NS_PER_S:.6f} s (log time)"
    wall_ns = scan.wall_time_ns(log_ns)
    if wall_ns is not None:
        utc = datetime.fromtimestamp(wall_ns / NS_PER_S, tz=timezone.utc)
        text += f"  {utc.strftime('%Y-%m-%dT%H:%M:%S.%f')}Z UTC"
    return text


# ---------------------------------------------------------------------------- export
def _run_export(args: argparse.Namespace) -> int:
    count, scan = export_can(args.file, args.format, args.out, force=args.force)
    print(f"wrote {count} CAN frames to {args.out} ({args.format})")
    if scan.truncated:
        print(f"offroad log: warning: {args.file} is truncated; exported up to the last complete record",
              file=sys.stderr)
    return 0


def export_can(path: str | Path, fmt: str, out: str | Path, force: bool = False) -> tuple[int, LogScan]:
    """Write every frame of /can/rx and /can/tx of ``path`` to ``out`` in time order; returns (count, scan).

    Timestamps are UTC seconds when the log has its offroad.clock record, else log-time seconds.
    Raises ValueError naming the file when it holds no CAN frame or a malformed one, and OutputError
    (a ValueError) when ``out`` is ``path`` or exists and ``force`` is not set; ``out`` is written
    under a temporary name and renamed into place, so a failed export leaves no partial file."""
    if fmt not in EXPORT_FORMATS:
        raise ValueError(f"unknown export format {fmt!r}; known: {', '.join(EXPORT_FORMATS)}")
    check_output(out, [path], force)
    records: list[tuple[int, int, dict]] = []

    def collect(_channel, message) -> None:
        try:
            records.append((message.log_time, len(records), json.loads(message.data)))
        except ValueError as exc:
            raise ValueError(f"{path}: CAN frame #{len(records)} is not JSON: {exc}") from None

    scan = scan_log(path, on_message=collect, topics=(CAN_RX_TOPIC, CAN_TX_TOPIC))
    if not records:
        raise ValueError(f"{path}: no CAN frames ({CAN_RX_TOPIC}, {CAN_TX_TOPIC} are empty or absent)")
    records.sort()  # log time, then file order
    offset_ns = 0 if scan.clock is None else int(scan.clock["wall_time_ns"]) - int(scan.clock["monotonic_ns"])
    messages = []
    for log_ns, index, payload in records:
        try:
            messages.append(can_message_from_json(payload, (log_ns + offset_ns) / NS_PER_S))
        except ValueError as exc:
            raise ValueError(f"{path}: CAN frame #{index}: {exc}") from None
    with output_file(out, [path], force) as tmp:
        writer = can.io.CanutilsLogWriter(tmp, channel="can0") if fmt == "candump" else can.ASCWriter(tmp)
        try:
            for msg in messages:
                writer.on_message_received(msg)
        finally:
            writer.stop()
    return len(messages), scan
