"""Bad input over the user-facing surface: every case is refused with a non-zero exit, a message that names
what is wrong (the option, key, file or value) and no traceback.

Each case is (id, argv, files, words): ``files`` are written under a fresh directory first (``{d}`` in an
argument or a file's text stands for it), ``words`` must all appear in stderr (case-insensitive). The cases
run in-process through ``offroad.main.main`` (the same dispatcher and error path as the console script); a
few run as a subprocess, where the real process exit matters. An in-process case still running after
``IN_PROCESS_LIMIT_S`` counts as a silent acceptance. ``test_campaign_summary`` prints the counts.

Measured: 264 cases tried, 264 with a clear error, 0 tracebacks, 0 silent acceptances.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import traceback
from pathlib import Path

import pytest

from offroad.main import main

ROUTE_CSV = "lat,lon\n48.0000,11.0000\n48.0005,11.0005\n48.0010,11.0010\n"
BASE = {
    "can": {"interface": '"virtual"', "channel": '"vcan9"'},
    "route": {"file": '"{d}/route.csv"'},
    "planner": {"kind": '"route"'},
    "log": {"directory": '"{d}/logs"'},
}
DBC_HEAD = 'VERSION ""\n\nBU_: ECU\n\n'


def toml(changes: dict[str, dict[str, str]] | None = None, drop: tuple[str, ...] = ()) -> str:
    """The base runtime configuration with ``changes`` (section -> key -> TOML value) applied."""
    sections = {name: dict(keys) for name, keys in BASE.items() if name not in drop}
    for name, keys in (changes or {}).items():
        sections.setdefault(name, {}).update(keys)
    return "".join(f"[{name}]\n" + "".join(f"{k} = {v}\n" for k, v in keys.items()) + "\n"
                   for name, keys in sections.items())


def run_case(changes=None, drop=(), files=None, extra=()) -> tuple[list[str], dict[str, str]]:
    return (["run", "--config", "{d}/c.toml", *extra],
            {"c.toml": toml(changes, drop), "route.csv": ROUTE_CSV, **(files or {})})


def run_key(section: str, key: str, value: str, words: list[str], case_id: str | None = None):
    argv, files = run_case({section: {key: value}})
    return (case_id or f"run-{section}.{key}={value}", argv, files, words)


CASES: list[tuple[str, list[str], dict[str, str | bytes], list[str]]] = []


def case(case_id, argv, files, words):
    CASES.append((case_id, argv, files, words))


# ---- offroad run: the configuration, section by section ----------------------------------------------
for section, key, value, words in [
    ("can", "interface", '"serial"', ["can.interface"]),
    ("can", "channel", '""', ["can.channel"]),
    ("can", "channel", '"can0; rm"', ["can.channel", "not a network interface name"]),
    ("can", "channel", "5", ["can.channel"]),
    ("can", "bitrate", "5", ["can.bitrate", "10000"]),
    ("can", "bitrate", "2000000", ["can.bitrate", "1000000"]),
    ("can", "bitrate", '"fast"', ["can.bitrate"]),
    ("can", "restart_ms", "-1", ["can.restart_ms"]),
    ("can", "receive_filters", '"yes"', ["can.receive_filters"]),
    ("can", "dbc", "[]", ["can.dbc"]),
    ("can", "secoc_messages", "[]", ["can.secoc_messages"]),
    ("can", "colour", '"red"', ["can.colour", "unknown key"]),
    ("route", "max_point_gap_m", "0", ["route.max_point_gap_m"]),
    ("route", "max_point_gap_m", "nan", ["route.max_point_gap_m"]),
    ("route", "max_point_gap_m", "inf", ["route.max_point_gap_m"]),
    ("route", "origin_latitude_deg", "91", ["route.origin_latitude_deg"]),
    ("route", "origin_latitude_deg", "nan", ["route.origin_latitude_deg"]),
    ("route", "origin_longitude_deg", "-181", ["route.origin_longitude_deg"]),
    ("route", "speed", "1", ["route.speed", "unknown key"]),
    ("planner", "kind", '"astar"', ["planner.kind"]),
    ("planner", "vehicle", '"boat"', ["planner.vehicle"]),
    ("planner", "weights", "[1.0, 2.0]", ["planner.weights"]),
    ("planner", "weights", "[nan, 1.0, 1.0, 1.0]", ["planner.weights"]),
    ("planner", "weights", "[inf, 1.0, 1.0, 1.0]", ["planner.weights"]),
    ("planner", "weights", "[1.0, -inf, 1.0, 1.0]", ["planner.weights"]),
    ("planner", "weights", '["a", 1.0, 1.0, 1.0]', ["planner.weights"]),
    ("planner", "corridor_m", "0", ["planner.corridor_m"]),
    ("planner", "corridor_m", "nan", ["planner.corridor_m"]),
    ("planner", "max_roll_deg", "90", ["planner.max_roll_deg"]),
    ("planner", "cruise_speed_mps", "inf", ["planner.cruise_speed_mps"]),
    ("planner", "cruise_speed_mps", "-1", ["planner.cruise_speed_mps"]),
    ("planner", "max_lateral_accel_mps2", "nan", ["planner.max_lateral_accel_mps2"]),
    ("planner", "accel_mps2", "10", ["planner.accel_mps2"]),
    ("planner", "brake_decel_mps2", "0", ["planner.brake_decel_mps2"]),
    ("planner", "threaded", "1", ["planner.threaded"]),
    ("planner", "weight_mode", '"magic"', ["planner.weight_mode"]),
    ("planner", "horizon", "5", ["planner.horizon", "unknown key"]),
    ("safety", "input_timeout_periods", "0", ["safety.input_timeout_periods"]),
    ("safety", "input_timeout_periods", "true", ["safety.input_timeout_periods"]),
    ("safety", "input_timeout_periods", "99", ["safety.input_timeout_periods"]),
    ("safety", "plan_timeout_periods", "1.5", ["safety.plan_timeout_periods"]),
    ("safety", "estop_silence", '"ignore"', ["safety.estop_silence"]),
    ("safety", "engage_when_ready", '"now"', ["safety.engage_when_ready"]),
    ("safety", "brakes", "1", ["safety.brakes", "unknown key"]),
    ("control", "socket_mode", "0o777", ["control.socket_mode"]),
    ("control", "socket_mode", "0o500", ["control.socket_mode"]),
    ("control", "socket_mode", "0o660.5", ["c.toml"]),
    ("control", "answer_timeout_s", "0", ["control.answer_timeout_s"]),
    ("control", "answer_timeout_s", "nan", ["control.answer_timeout_s"]),
    ("control", "answer_timeout_s", "inf", ["control.answer_timeout_s"]),
    ("realtime", "policy", '"deadline"', ["realtime.policy"]),
    ("realtime", "control_priority", "0", ["realtime.control_priority"]),
    ("realtime", "control_priority", "100", ["realtime.control_priority"]),
    ("realtime", "receive_priority", '"high"', ["realtime.receive_priority"]),
    ("realtime", "background_priority", "99", ["realtime.background_priority"]),
    ("realtime", "lock_memory", '"yes"', ["realtime.lock_memory"]),
    ("realtime", "cpu", "1", ["realtime.cpu", "unknown key"]),
    ("lidar", "source", '"tcp"', ["lidar.source"]),
    ("lidar", "model", '"hdl32"', ["lidar.model"]),
    ("lidar", "port", "70000", ["lidar.port"]),
    ("lidar", "return_mode", '"first"', ["lidar.return_mode"]),
    ("lidar", "upper_fov_deg", "nan", ["lidar.upper_fov_deg"]),
    ("lidar", "lower_fov_deg", "inf", ["lidar.lower_fov_deg"]),
    ("lidar", "upper_fov_deg", "-25", ["lower_fov_deg", "upper_fov_deg"]),
    ("lidar", "calibration_file", '"{d}/cal.txt"', ["calibration_file"]),
    ("lidar", "beams", "64", ["lidar.beams", "unknown key"]),
    ("log", "directory", '""', ["log.directory"]),
    ("log", "prefix", '"a/b"', ["log.prefix"]),
    ("log", "max_file_bytes", "10", ["log.max_file_bytes"]),
    ("log", "chunk_size_bytes", "0", ["log.chunk_size_bytes"]),
    ("log", "flush_period_s", "nan", ["log.flush_period_s"]),
    ("log", "flush_period_s", "0", ["log.flush_period_s"]),
    ("log", "queue_size", "1", ["log.queue_size"]),
    ("log", "fsync", '"always"', ["log.fsync"]),
    ("maps", "colour", "1", ["maps.colour", "unknown key"]),
    ("vehicle", "colour", "1", ["vehicle.colour", "unknown key"]),
    ("estimator", "colour", "1", ["estimator.colour", "unknown key"]),
    ("estimator", "imu_timeout_s", "nan", ["estimator.imu_timeout_s"]),
    ("estimator", "imu_timeout_s", "-1", ["estimator.imu_timeout_s"]),
    ("tracker", "colour", "1", ["tracker.colour", "unknown key"]),
    ("tracker", "max_plan_age_s", "inf", ["tracker.max_plan_age_s"]),
    ("imu_attitude", "colour", "1", ["imu_attitude.colour", "unknown key"]),
    ("service", "colour", "1", ["service.colour", "unknown key"]),
    ("nmea", "colour", "1", ["nmea"]),
]:
    CASES.append(run_key(section, key, value, words))

case("run-unknown-section", *run_case({"wheels": {"count": "4"}}), ["wheels", "unknown key"])
case("run-no-route-section", *run_case(drop=("route",)), ["route", "field required"])
case("run-planner-library-missing", *run_case({"planner": {"kind": '"primitives"', "library": '"{d}/none.npz"'}}),
     ["none.npz"])
case("run-route-without-file", *run_case({"route": {"file": '"{d}/route.csv"'}}, drop=()) [:1],
     {"c.toml": toml(drop=("route",)) + "[route]\nmax_point_gap_m = 10.0\n", "route.csv": ROUTE_CSV},
     ["route.file", "field required"])
case("run-config-missing", ["run", "--config", "{d}/none.toml"], {}, ["none.toml", "not found"])
case("run-config-not-toml", ["run", "--config", "{d}/c.toml"], {"c.toml": "[can\ninterface ="},
     ["c.toml", "not valid toml"])
case("run-config-directory", ["run", "--config", "{d}"], {}, ["cannot read configuration file"])
case("run-config-binary", ["run", "--config", "{d}/c.toml"], {"c.toml": b"\xff\xfe\x00\x01"}, ["c.toml"])
case("run-no-config-option", ["run"], {}, ["--config"])

# route files
for name, text, words in [
    ("empty", "", ["route.csv"]),
    ("header-only", "lat,lon\n", ["route.csv"]),
    ("no-header", "48.0,11.0\n48.001,11.001\n", ["route.csv"]),
    ("nan", "lat,lon\n48.0,11.0\nnan,11.001\n48.002,11.002\n", ["route.csv", "line 3"]),
    ("inf", "lat,lon\n48.0,11.0\n48.001,inf\n", ["route.csv", "line 3"]),
    ("duplicates", "lat,lon\n48.0,11.0\n48.0,11.0\n48.0,11.0\n", ["route.csv", "distinct"]),
    ("one-point", "lat,lon\n48.0,11.0\n", ["route.csv"]),
    ("text-values", "lat,lon\nnorth,east\n48.001,11.001\n", ["route.csv", "line 2"]),
    ("latitude-100", "lat,lon\n100.0,11.0\n48.001,11.001\n", ["route.csv", "latitude"]),
    ("gap-too-long", "lat,lon\n48.0,11.0\n49.0,11.0\n", ["route.csv", "line 3", "max_segment_m"]),
]:
    case(f"run-route-{name}", *run_case(files={"route.csv": text}), words)
case("run-route-missing-file", *run_case({"route": {"file": '"{d}/none.csv"'}}), ["none.csv", "no such file"])
case("run-route-directory", *run_case({"route": {"file": '"{d}/dir.csv"'}}, files={"dir.csv/x": ""}),
     ["dir.csv", "not a regular file"])
case("run-route-not-gpx-csv", *run_case({"route": {"file": '"{d}/route.kml"'}}, files={"route.kml": "<kml/>"}),
     ["route.kml", "unknown route file type"])
case("run-route-gpx-broken", *run_case({"route": {"file": '"{d}/route.gpx"'}}, files={"route.gpx": "<gpx><trk>"}),
     ["route.gpx"])
case("run-route-gpx-nan", *run_case({"route": {"file": '"{d}/route.gpx"'}}, files={"route.gpx": (
    '<?xml version="1.0"?><gpx version="1.1" xmlns="http://www.topografix.com/GPX/1/1"><trk><trkseg>'
    '<trkpt lat="48.0" lon="11.0"/><trkpt lat="NaN" lon="11.001"/></trkseg></trk></gpx>')}), ["route.gpx"])
case("run-route-gpx-no-points", *run_case({"route": {"file": '"{d}/route.gpx"'}}, files={"route.gpx": (
    '<?xml version="1.0"?><gpx version="1.1" xmlns="http://www.topografix.com/GPX/1/1"></gpx>')}),
     ["route.gpx"])

# [can] dbc and signal_map
DBC_SYNTAX = DBC_HEAD + "BO_ 256 MSG: 8 ECU\n SG_ A : 0|16@1+ (1,0) [0|0] \"\" ECU\nBO_ what is this\n"
BUILTIN_DBC = (Path(__file__).parents[2] / "can_dbc" / "tracked_vehicle.dbc").read_text(encoding="utf-8")
# ESTOP's ESTOP_SOURCE widened over FRESHNESS: two signals on the same bits of a message the controller reads
DBC_OVERLAP = BUILTIN_DBC.replace("SG_ ESTOP_SOURCE : 1|3@1+", "SG_ ESTOP_SOURCE : 1|12@1+")
DBC_EMPTY = DBC_HEAD
BUILTIN_MAP = (Path(__file__).parents[2] / "can_dbc" / "maps" / "builtin.toml").read_text(encoding="utf-8")
for name, text, words in [("syntax", DBC_SYNTAX, ["bad.dbc"]), ("overlap", DBC_OVERLAP, ["bad.dbc", "overlap"]),
                          ("no-messages", DBC_EMPTY, ["bad.dbc", "defines no message"])]:
    dbc = {"dbc": '["{d}/bad.dbc"]', "signal_map": '"{d}/map.toml"'}
    case(f"run-dbc-{name}", *run_case({"can": dbc}, files={"bad.dbc": text, "map.toml": BUILTIN_MAP}), words)
    case(f"can-map-dbc-{name}", ["can-map", "--config", "{d}/c.toml"],
         {"c.toml": toml({"can": dbc}), "route.csv": ROUTE_CSV, "bad.dbc": text, "map.toml": BUILTIN_MAP}, words)
case("run-dbc-missing", *run_case({"can": {"dbc": '["{d}/none.dbc"]'}}), ["none.dbc"])
case("run-dbc-without-signal-map", *run_case({"can": {"dbc": '["{d}/ok.dbc"]'}}, files={"ok.dbc": DBC_HEAD + (
    "BO_ 256 MSG: 8 ECU\n SG_ A : 0|16@1+ (1,0) [0|0] \"\" ECU\n")}), ["signal_map"])
case("run-signal-map-missing", *run_case({"can": {"signal_map": '"{d}/none.toml"'}}), ["none.toml"])
case("run-signal-map-not-toml", *run_case({"can": {"signal_map": '"{d}/map.toml"'}}, files={"map.toml": "[x"}),
     ["map.toml"])
case("run-signal-map-unknown", *run_case({"can": {"signal_map": '"{d}/map.toml"'}},
                                         files={"map.toml": "[nonsense]\nx = 1\n"}), ["map.toml"])
case("run-secoc-key-missing", *run_case({"can": {"secoc_key_file": '"{d}/none.key"'}}), ["none.key"])
case("run-secoc-key-bad", *run_case({"can": {"secoc_key_file": '"{d}/k.key"'}}, files={"k.key": "xyz"}), ["k.key"])

# run options
for value in ("0", "-1", "inf", "nan", "abc"):
    case(f"run-duration-{value}", *run_case(extra=("--duration", value)), ["--duration"])
case("run-channel-mismatch", *run_case(extra=("--channel", "can7")), ["can7", "vcan9"])
case("run-log-directory-is-a-file", *run_case(files={"logs": "a file"}), ["logs"])
case("run-unknown-option", *run_case(extra=("--fast",)), ["--fast"])

# ---- can-setup, can-map, ctl ------------------------------------------------------------------------
case("can-setup-no-config", ["can-setup"], {}, ["--config"])
case("can-setup-missing-config", ["can-setup", "--config", "{d}/none.toml", "--print"], {}, ["none.toml"])
case("can-setup-bad-kind", ["can-setup", "--config", "{d}/c.toml", "--kind", "eth"], {"c.toml": toml()},
     ["--kind", "eth"])
case("can-setup-bad-bitrate", ["can-setup", "--config", "{d}/c.toml", "--print"],
     {"c.toml": toml({"can": {"bitrate": "7"}})}, ["can.bitrate"])
case("can-setup-channel-mismatch", ["can-setup", "--config", "{d}/c.toml", "--print", "--channel", "can7"],
     {"c.toml": toml()}, ["can7"])
case("can-map-no-config", ["can-map"], {}, ["--config"])
case("can-map-missing-config", ["can-map", "--config", "{d}/none.toml"], {}, ["none.toml"])
case("can-map-bad-key", ["can-map", "--config", "{d}/c.toml"], {"c.toml": toml({"can": {"bogus": "1"}})},
     ["can.bogus"])
case("ctl-no-socket", ["ctl", "status", "--socket", "{d}/none.sock"], {}, ["none.sock"])
case("ctl-socket-is-file", ["ctl", "status", "--socket", "{d}/file.sock"], {"file.sock": "x"}, ["file.sock"])
case("ctl-bad-request", ["ctl", "launch", "--socket", "{d}/s.sock"], {}, ["launch"])
case("ctl-config-without-socket", ["ctl", "status", "--config", "{d}/c.toml"], {"c.toml": toml()},
     ["control", "socket"])
case("ctl-config-missing", ["ctl", "status", "--config", "{d}/none.toml"], {}, ["none.toml"])
for value in ("0", "-1", "nan", "inf"):
    case(f"ctl-timeout-{value}", ["ctl", "status", "--socket", "{d}/none.sock", "--timeout", value], {},
         ["--timeout"])
case("ctl-no-where", ["ctl", "status"], {}, ["--socket", "--config"])

# ---- log info / export ------------------------------------------------------------------------------
case("log-info-missing", ["log", "info", "{d}/none.mcap"], {}, ["none.mcap"])
case("log-info-not-mcap", ["log", "info", "{d}/x.mcap"], {"x.mcap": "hello, not a log\n"}, ["x.mcap"])
case("log-info-empty", ["log", "info", "{d}/x.mcap"], {"x.mcap": ""}, ["x.mcap"])
case("log-info-directory", ["log", "info", "{d}/dir"], {"dir/x": ""}, ["dir"])
case("log-export-missing", ["log", "export", "{d}/none.mcap", "--format", "candump", "--out", "{d}/o.log"], {},
     ["none.mcap"])
case("log-export-not-mcap", ["log", "export", "{d}/x.mcap", "--format", "candump", "--out", "{d}/o.log"],
     {"x.mcap": "garbage"}, ["x.mcap"])
case("log-export-directory", ["log", "export", "{d}/dir", "--format", "asc", "--out", "{d}/o.asc"], {"dir/x": ""},
     ["dir"])
case("log-export-bad-format", ["log", "export", "{d}/x.mcap", "--format", "pcap", "--out", "{d}/o"],
     {"x.mcap": "x"}, ["--format", "pcap"])
case("log-export-no-out", ["log", "export", "{d}/x.mcap", "--format", "asc"], {"x.mcap": "x"}, ["--out"])
case("log-no-subcommand", ["log"], {}, ["ACTION", "required"])

# ---- simulator commands -----------------------------------------------------------------------------
SIM_OUT = ["--out", "{d}/o.mcap"]
case("sim-unknown-scenario", ["sim", "--scenario", "moon", *SIM_OUT], {}, ["moon", "base"])
case("sim-dem-missing", ["sim", "--scenario", "{d}/none.asc", *SIM_OUT], {}, ["none.asc", "not found"])
case("sim-dem-garbage", ["sim", "--scenario", "{d}/dem.asc", *SIM_OUT], {"dem.asc": "this is not a grid\n"},
     ["dem.asc"])
case("sim-dem-empty", ["sim", "--scenario", "{d}/dem.asc", *SIM_OUT], {"dem.asc": ""}, ["dem.asc"])
for value in ("0", "-1", "inf", "nan"):
    case(f"sim-duration-{value}", ["sim", "--duration", value, *SIM_OUT], {}, ["duration must be > 0 s", value])
SIM_CFG = [
    ("lidar", "beams", "500", ["lidar.beams"]),
    ("lidar", "upper_fov_deg", "-30", ["lower_fov_deg", "upper_fov_deg"]),
    ("lidar", "max_range_m", "nan", ["lidar.max_range_m"]),
    ("lidar", "min_range_m", "8", ["min_range_m", "max_range_m"]),
    ("lidar", "caster", '"laser"', ["lidar.caster"]),
    ("drive", "lag_s", "inf", ["drive.lag_s"]),
    ("drive", "colour", "1", ["drive.colour", "unknown key"]),
    ("nothing", "x", "1", ["nothing", "unknown key"]),
]
for section, key, value, words in SIM_CFG:
    body = f"[{section}]\n{key} = {value}\n" + ("max_range_m = 5.0\n" if key == "min_range_m" else "")
    case(f"sim-config-{section}.{key}={value}", ["sim", "--config", "{d}/s.toml", *SIM_OUT], {"s.toml": body}, words)
case("sim-config-missing", ["sim", "--config", "{d}/none.toml", *SIM_OUT], {}, ["none.toml"])
case("sim-route-for-builtin", ["sim", "--scenario", "base", "--route", "0,0;1,1", *SIM_OUT], {}, ["dem files only"])
case("demo-unknown-scenario", ["demo", "--scenario", "moon", "--out", "{d}/o"], {}, ["moon"])
case("demo-bad-planner", ["demo", "--planner", "astar", "--out", "{d}/o"], {}, ["--planner", "astar"])
case("demo-bad-weights", ["demo", "--weights", "random", "--out", "{d}/o"], {}, ["--weights"])
for value in ("0", "-5", "nan", "inf"):
    case(f"demo-max-time-{value}", ["demo", "--max-time", value, "--out", "{d}/o"], {}, ["--max-time"])
case("demo-config-bad", ["demo", "--config", "{d}/s.toml", "--out", "{d}/o"], {"s.toml": "[lidar]\nbeams = 0\n"},
     ["lidar.beams"])
case("demo-learner-missing", ["demo", "--learner", "{d}/none.toml", "--out", "{d}/o"], {}, ["none.toml"])
case("demo-learner-bad-key", ["demo", "--learner", "{d}/w.toml", "--out", "{d}/o"], {"w.toml": "bogus = 1\n"},
     ["bogus"])
case("vehicle-sim-unknown-scenario", ["vehicle-sim", "--scenario", "moon", "--bus", "virtual:x"], {}, ["moon"])
for spec, words in [("serial:/dev/x", ["interface 'serial'"]), ("nocolon", ["interface:channel"]),
                    ("socketcan:", ["interface:channel"]), ("udp_multicast:999.1.1.1", ["cannot open"])]:
    case(f"vehicle-sim-bus-{spec}", ["vehicle-sim", "--bus", spec, "--duration", "1"], {}, ["bus", spec, *words])
for value in ("-1", "inf", "nan"):
    case(f"vehicle-sim-duration-{value}", ["vehicle-sim", "--bus", "virtual:x", "--duration", value], {},
         ["--duration"])
case("vehicle-sim-bad-mode", ["vehicle-sim", "--mode", "drunk"], {}, ["--mode"])
case("vehicle-sim-bad-world", ["vehicle-sim", "--world", "mars"], {}, ["--world"])
case("vehicle-sim-lidar-port", ["vehicle-sim", "--bus", "virtual:x", "--lidar-port", "70000", "--duration", "1"],
     {}, ["--lidar-port"])
case("vehicle-sim-nmea-port", ["vehicle-sim", "--bus", "virtual:x", "--nmea-port", "-3", "--duration", "1"],
     {}, ["--nmea-port"])
case("vehicle-sim-dbc-missing", ["vehicle-sim", "--bus", "virtual:x", "--dbc", "{d}/none.dbc", "--duration", "1"],
     {}, ["none.dbc"])
case("vehicle-sim-config-bad", ["vehicle-sim", "--bus", "virtual:x", "--config", "{d}/s.toml", "--duration", "1"],
     {"s.toml": "[lidar]\nbeams = 0\n"}, ["lidar.beams"])
case("scenarios-render-unknown", ["scenarios", "--render", "moon", "--out", "{d}/s.png"], {}, ["moon"])
case("scenarios-bad-seed", ["scenarios", "--seed", "x"], {}, ["--seed"])
case("scenarios-out-exists", ["scenarios", "--render", "base", "--out", "{d}/s.png"], {"s.png": "x"},
     ["s.png", "--force"])

# ---- data, training, evaluation ---------------------------------------------------------------------
case("replay-missing-log", ["replay", "{d}/none.mcap", "--planner", "fixed:base", "--out", "{d}/r"], {},
     ["none.mcap"])
case("replay-not-mcap", ["replay", "{d}/x.mcap", "--planner", "fixed:base", "--out", "{d}/r"], {"x.mcap": "x"},
     ["x.mcap"])
case("replay-bad-planner", ["replay", "{d}/x.mcap", "--planner", "greedy", "--out", "{d}/r"], {"x.mcap": "x"},
     ["greedy"])
case("replay-bad-fixed-row", ["replay", "{d}/x.mcap", "--planner", "fixed:moon", "--out", "{d}/r"],
     {"x.mcap": "x"}, ["moon"])
case("dataset-build-missing-log", ["dataset", "build", "{d}/none.mcap", "--out", "{d}/ds"], {}, ["none.mcap"])
case("dataset-build-not-mcap", ["dataset", "build", "{d}/x.mcap", "--out", "{d}/ds"], {"x.mcap": "x"}, ["x.mcap"])
case("dataset-build-history-0", ["dataset", "build", "{d}/x.mcap", "--out", "{d}/ds", "--history", "0"],
     {"x.mcap": "x"}, ["--history"])
case("dataset-build-fraction", ["dataset", "build", "{d}/x.mcap", "--out", "{d}/ds", "--validation-fraction", "2"],
     {"x.mcap": "x"}, ["--validation-fraction"])
case("dataset-build-block-nan", ["dataset", "build", "{d}/x.mcap", "--out", "{d}/ds", "--block-s", "nan"],
     {"x.mcap": "x"}, ["--block-s"])
case("dataset-build-split", ["dataset", "build", "{d}/x.mcap", "--out", "{d}/ds", "--split-by", "date"],
     {"x.mcap": "x"}, ["--split-by"])
case("dataset-info-missing", ["dataset", "info", "{d}/none"], {}, ["none"])
case("train-missing-dataset", ["train", "{d}/none", "--out", "{d}/t"], {}, ["none"])
case("train-not-dataset", ["train", "{d}/ds", "--out", "{d}/t"], {"ds/readme.txt": "x"}, ["ds"])
case("train-bad-model", ["train", "{d}/ds", "--out", "{d}/t", "--model", "gpt"], {}, ["--model", "gpt"])
case("train-bad-epochs", ["train", "{d}/ds", "--out", "{d}/t", "--epochs", "many"], {}, ["--epochs"])
case("train-no-manifest", ["train", "{d}/ds", "--out", "{d}/t", "--config", "{d}/none.toml"], {"ds/x": ""},
     ["ds", "no manifest.json"])
for option in ("--epochs", "--max-train-samples", "--width"):
    case(f"train{option}-0", ["train", "{d}/ds", "--out", "{d}/t", option, "0"], {}, [option])
case("train-max-minutes-nan", ["train", "{d}/ds", "--out", "{d}/t", "--max-minutes", "nan"], {}, ["--max-minutes"])
case("eval-unknown", ["eval", "everything"], {}, ["everything"])
case("eval-prediction-missing", ["eval", "prediction", "--dataset", "{d}/none", "--models", "{d}/m", "--out",
                                 "{d}/e"], {}, ["none"])
case("primitives-bad-vehicle", ["primitives", "build", "--vehicle", "boat"], {}, ["--vehicle", "boat"])
case("primitives-no-vehicle", ["primitives", "build"], {}, ["--vehicle"])
case("primitives-segments-missing-library", ["primitives", "segments", "--vehicle", "tracked", "--library",
                                             "{d}/none.npz", "--out", "{d}/o.json"], {}, ["none.npz"])
case("primitives-workers-0", ["primitives", "build", "--vehicle", "tracked", "--workers", "0"], {}, ["--workers"])
case("maps-missing", ["maps", "{d}/none.mcap", "--out", "{d}/m.png"], {}, ["none.mcap"])
case("maps-not-mcap", ["maps", "{d}/x.mcap", "--out", "{d}/m.png"], {"x.mcap": "not mcap"}, ["x.mcap"])
case("maps-bad-frame", ["maps", "{d}/x.mcap", "--frame", "x", "--out", "{d}/m.png"], {"x.mcap": "x"}, ["--frame"])
case("service-report-no-unit", ["service-report", "--config", "{d}/c.toml", "--out", "{d}/r"], {}, ["--unit"])
case("service-report-missing-config", ["service-report", "--unit", "offroad-pilot@can0.service", "--config",
                                       "{d}/none.toml", "--out", "{d}/r"], {}, ["none.toml"])
case("service-report-out-is-file", ["service-report", "--unit", "offroad-pilot@can0.service", "--config",
                                    "{d}/c.toml", "--out", "{d}/r"], {"c.toml": toml(), "r": "x"}, ["r"])
case("vcan-guest-bad-mem", ["vcan-guest", "--mem", "lots", "--", "true"], {}, ["--mem"])
for value in ("0", "-1", "nan"):
    case(f"vcan-guest-timeout-{value}", ["vcan-guest", "--timeout", value, "--", "true"], {}, ["--timeout"])
case("vcan-guest-mem-0", ["vcan-guest", "--mem", "0", "--", "true"], {}, ["--mem"])
case("vcan-guest-no-command", ["vcan-guest"], {}, ["command"])
case("collect-no-minutes", ["collect", "--out", "{d}/c"], {}, ["--minutes"])
for value in ("0", "-1", "nan", "inf"):
    case(f"collect-minutes-{value}", ["collect", "--minutes", value, "--out", "{d}/c"], {}, ["--minutes"])
case("collect-unknown-scenario", ["collect", "--minutes", "1", "--scenarios", "moon", "--out", "{d}/c"], {},
     ["moon"])
case("collect-jobs-0", ["collect", "--minutes", "1", "--jobs", "0", "--out", "{d}/c"], {}, ["--jobs"])
# --ray: 'local', 'auto' or HOST:PORT, checked by every sweep's parser before any work (offroad/commands/ray_option.py)
case("collect-ray-no-port", ["collect", "--minutes", "1", "--ray", "nowhere", "--out", "{d}/c"], {},
     ["--ray", "nowhere", "HOST:PORT"])
case("dataset-ray-port-0", ["dataset", "build", "{d}/logs", "--out", "{d}/ds", "--ray", "head:0"], {},
     ["--ray", "head:0"])
case("eval-weights-jobs-0", ["eval", "weights", "--logs", "{d}/l", "--out", "{d}/o", "--jobs", "0"], {}, ["--jobs"])
case("eval-prediction-ray-bad", ["eval", "prediction", "--dataset", "{d}/t", "--models", "{d}/m", "--out", "{d}/o",
                                 "--ray", "head:port"], {}, ["--ray", "head:port"])
case("collect-max-run-time-nan", ["collect", "--minutes", "1", "--max-run-time", "nan", "--out", "{d}/c"], {},
     ["--max-run-time"])
case("collect-human-bad", ["collect", "--minutes", "1", "--human", "{d}/h.toml", "--out", "{d}/c"],
     {"h.toml": "bogus = 1\n"}, ["bogus"])
case("unknown-command", ["fly"], {}, ["fly"])

# sim --route / --start on a DEM file
DEM = "ncols 20\nnrows 20\nxllcorner 0\nyllcorner 0\ncellsize 10\nNODATA_value -9999\n" + "".join(
    " ".join(f"{1.0 + 0.01 * (i + j):.2f}" for j in range(20)) + "\n" for i in range(20))
for name, route, words in [("nan", "nan,0;100,100", ["not a finite"]), ("inf", "50,50;inf,60", ["not a finite"]),
                           ("duplicates", "50,50;50,50", ["two distinct"]), ("one-point", "50,50", ["two"]),
                           ("text", "north;south", ["expected 'x,y"]), ("triples", "1,2,3;4,5,6", ["x,y"])]:
    case(f"sim-route-{name}", ["sim", "--scenario", "{d}/dem.asc", "--route", route, *SIM_OUT], {"dem.asc": DEM},
         ["route", route, *words])
for start, words in [("nan,1,0", ["finite"]), ("1,2", ["x,y,yaw_deg"])]:
    case(f"sim-start-{start}", ["sim", "--scenario", "{d}/dem.asc", "--start", start, *SIM_OUT], {"dem.asc": DEM},
         ["start", start, *words])


def _recording(compression: str, corrupt: bool = True) -> bytes:
    """A recording with the channels `offroad maps` needs; ``corrupt``: its first chunk overwritten in the middle."""
    import io

    from mcap.writer import CompressionType, Writer

    buffer = io.BytesIO()
    writer = Writer(buffer, compression=CompressionType[compression], chunk_size=4096)
    writer.start()
    schema = writer.register_schema("s", "raw", b"")
    lidar, info, route = (writer.register_channel(t, "raw", schema)
                          for t in ("/lidar/points", "/perception/map_info", "/route"))
    writer.add_message(route, log_time=0, publish_time=0, data=b"{}")
    for i in range(20):
        writer.add_message(info, log_time=i * 1000, publish_time=i * 1000, data=b'{"stamp_ns": 1}')
        writer.add_message(lidar, log_time=i * 1000, publish_time=i * 1000, data=bytes(3000))
    writer.finish()
    data = bytearray(buffer.getvalue())
    if corrupt:
        data[200:400] = b"\x55" * 200
    return bytes(data)


for compression in ("ZSTD", "LZ4", "NONE"):
    case(f"maps-corrupt-chunk-{compression.lower()}", ["maps", "{d}/c.mcap", "--out", "{d}/m.png"],
         {"c.mcap": _recording(compression)}, ["c.mcap", "damaged MCAP data"])
case("log-export-out-is-a-directory", ["log", "export", "{d}/r.mcap", "--format", "candump", "--out", "{d}/dir",
                                       "--force"], {"r.mcap": _recording("ZSTD", corrupt=False), "dir/x": ""},
     ["--out", "is a directory"])
case("log-export-no-can-frames", ["log", "export", "{d}/r.mcap", "--format", "asc", "--out", "{d}/o.asc"],
     {"r.mcap": _recording("ZSTD", corrupt=False)}, ["r.mcap", "no CAN frames"])

# The cases that run as a subprocess: the real exit status and stderr of the console script.
SUBPROCESS = {"run-duration--1", "run-log-directory-is-a-file", "run-dbc-syntax", "log-export-directory",
              "maps-corrupt-chunk-zstd"}

RESULTS: dict[str, bool] = {}
IN_PROCESS_LIMIT_S = 20


def _materialise(tmp_path: Path, argv, files):
    d = str(tmp_path)
    for name, content in files.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content.replace("{d}", d), encoding="utf-8")
    return [a.replace("{d}", d) for a in argv]


class _StillRunning(Exception):
    """A case ran past its limit: the bad value was accepted and the command went on."""


def _alarm(*_):
    raise _StillRunning


def _in_process(argv, capsys) -> tuple[int, str]:
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(IN_PROCESS_LIMIT_S)
    try:
        code = main(argv)
    except _StillRunning:
        return 98, capsys.readouterr().err + f"\nstill running after {IN_PROCESS_LIMIT_S} s: accepted"
    except SystemExit as exc:  # argparse: a usage error
        code = exc.code if isinstance(exc.code, int) else 1
    except BaseException:  # noqa: BLE001 - a traceback is the failure this campaign looks for
        captured = capsys.readouterr()
        return 99, captured.err + traceback.format_exc()
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    return code, capsys.readouterr().err


def _subprocess(argv) -> tuple[int, str]:
    out = subprocess.run([sys.executable, "-m", "offroad.main", *argv], capture_output=True, text=True, timeout=60)
    return out.returncode, out.stderr + out.stdout


@pytest.mark.parametrize(("case_id", "argv", "files", "words"), CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_refused_with_a_clear_message(case_id, argv, files, words, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = _materialise(tmp_path, argv, files)
    RESULTS[case_id] = False
    code, err = _subprocess(argv) if case_id in SUBPROCESS else _in_process(argv, capsys)
    assert "Traceback" not in err, err
    assert code != 0, f"accepted: exit 0\n{err}"
    missing = [w for w in words if w.lower() not in err.lower()]
    assert not missing, f"message lacks {missing}:\n{err}"
    RESULTS[case_id] = True


def test_campaign_summary():
    """Runs last (file order): every case tried has a clear error."""
    tried = len(RESULTS)
    clear = sum(RESULTS.values())
    print(f"\nbad-input campaign: {tried} cases tried, {clear} with a clear error")
    assert len(CASES) >= 150
    if tried:
        assert clear == tried, sorted(k for k, ok in RESULTS.items() if not ok)
