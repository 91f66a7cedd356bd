"""deploy/offroad-pilot@.service under a real systemd: PID 1 of a user-mode Linux guest with udev
(lab/vcan/systemd_guest.py). The unit files are installed unchanged in the guest's /etc/systemd/system — with two
guest-only drop-ins, below — and enabled for vcan0; the deployment's paths are made in the guest's own layers
(/opt/offroad-pilot/.venv: this checkout's venv; /etc/offroad-pilot/config.toml and route.gpx; the ``offroad``
system user). One boot checks, in order:
1. the unit started by its [Install] WantedBy= the vcan0 device as udev announces it, READY (Type=notify) as
   User=offroad without capabilities, its control loop and CAN receive thread SCHED_FIFO under LimitRTPRIO=,
   its frames on vcan0;
2. the watchdog: the process stopped, killed WatchdogSec after its last ping (SIGABRT: Python's stack dump in the
   journal), restarted (Restart=on-failure);
3. the adapter dropping out (BindsTo=: stopped, cleanly, and not restarted) and coming back down (WantedBy=:
   started again, ExecStartPre= brings the link up);
4. OnFailure=: the unit failed for good (Restart=no for the rest of that boot) — the report of
   `offroad service-report` in /var/lib/offroad-pilot/failures, written as the offroad user (beside
   ExecStopPost='s of the same stop; ExecStopPost= alone reports the restarted kill of 2).
No simulated vehicle: its start in the guest's one CPU, beside the real-time controller, took 63 s (the HIL over
vcan is tests/socketcan/test_two_process_vcan.py). Runs wherever the SocketCAN guest can boot
(tests/test_socketcan_guest.py); there, a missing systemd, udev or overlay module is a failure, not a skip."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from lab.vcan.systemd_guest import run_systemd_guest, systemd_guest_unavailable, untraversable_dirs
from lab.vcan.uml_guest import guest_unavailable

# Run alone but beside the other guest (tests/exclusive_lock.py): the guest's watchdog windows (2–3 s) are the host's CPU
pytestmark = pytest.mark.exclusive(group="guest kernel")

REPO = Path(__file__).resolve().parents[1]
DEPLOY = REPO / "deploy"
OFFROAD = Path(sys.executable).with_name("offroad")
UNIT = "offroad-pilot@vcan0.service"

# As deploy/config.example.toml, with vcan0, the route planner and no LiDAR (the guest's CPU is slow)
CONFIG = """\
[can]
interface = "socketcan"
channel = "vcan0"
[route]
file = "/etc/offroad-pilot/route.gpx"
[log]
directory = "/var/log/offroad-pilot"
[planner]
kind = "route"
[lidar]
source = "none"
[control]
socket = "/run/offroad-pilot/control.sock"
[realtime]
policy = "fifo"
lock_memory = true
"""

# The changes to the units, as drop-ins. The guest runs Python's imports at a fraction of a vehicle computer's
# speed: activating to READY measured 20–58 s here (ExecStartPre's `offroad can-setup`, then `offroad run`), and
# over 60 s with the simulated vehicle beside it — the unit's TimeoutStartSec=60 would fail a start that is only
# slow; 180 s in the guest. And only where this checkout's interpreter lies under a home directory (here
# /root/.pyenv): ProtectHome=yes would hide it from the service; read-only instead.
SLOW_GUEST_DROP_IN = "[Service]\nTimeoutStartSec=180\n"
HOMES = (Path("/root"), Path("/home"), Path("/run/user"))
PROTECT_HOME_DROP_IN = "[Service]\nProtectHome=read-only\n"
# a checkout under /tmp (a CI clone): the unit's PrivateTmp= would hide its venv from the service
SHARED_TMP_DROP_IN = "[Service]\nPrivateTmp=no\n"


# The check, in the guest as root, once basic.target is reached; one JSON line at the end. Times are the guest's
# CLOCK_MONOTONIC, systemd's *TimestampMonotonic included.
CHECK = r"""
import json, os, re, signal, socket, struct, subprocess, time

UNIT, DEVICE = "offroad-pilot@vcan0.service", "sys-subsystem-net-devices-vcan0.device"
HOOK = "offroad-pilot-failed@offroad-pilot@vcan0.service.service"
FAILURES = "/var/lib/offroad-pilot/failures"
KEYS = ("ActiveState", "SubState", "Result", "MainPID", "NRestarts", "StatusText")
result = {"check_at_uptime_s": float(open("/proc/uptime").read().split()[0])}


def show(unit=UNIT):
    out = subprocess.run(["systemctl", "show", unit], capture_output=True, text=True).stdout
    return dict(line.split("=", 1) for line in out.splitlines() if "=" in line)


def wait(pred, timeout_s, what, seen=None):
    end = time.monotonic() + timeout_s
    while True:
        p = show()
        state = (p["ActiveState"], p["SubState"], p["Result"])
        if seen is not None and (not seen or seen[-1] != state):
            seen.append(state)
        if pred(p):
            return time.monotonic(), p
        if time.monotonic() > end:
            result["timed_out"] = {"waiting_for": what, "after_s": timeout_s, **{k: p.get(k) for k in KEYS}}
            print("RESULT " + json.dumps(result))
            raise SystemExit(1)
        time.sleep(0.05)


def mono(p, key):
    return int(p[key]) / 1e6


def frames(seconds):
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    s.bind(("vcan0",))
    s.settimeout(0.1)
    ids, end = {}, time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            can_id = struct.unpack("=I", s.recv(16)[:4])[0] & socket.CAN_EFF_MASK
        except socket.timeout:
            continue
        ids[hex(can_id)] = ids.get(hex(can_id), 0) + 1
    s.close()
    return ids


def journal(unit):
    return subprocess.run(["journalctl", "-u", unit, "-o", "cat", "--no-pager"], capture_output=True,
                          text=True).stdout


def keys(p):
    return {k: p.get(k) for k in KEYS}


result["enabled"] = subprocess.run(["systemctl", "is-enabled", UNIT], capture_output=True, text=True).stdout.strip()

# 1. started at boot by the device's Wants= (the [Install] section, enabled), READY, its frames on vcan0
t, p = wait(lambda p: p["ActiveState"] in ("active", "failed"), 200, "READY")
if p["ActiveState"] != "active":
    result["start"] = keys(p)
    print("RESULT " + json.dumps(result))
    raise SystemExit(1)
main = int(p["MainPID"])
status = open(f"/proc/{main}/status").read()
result["start"] = {**keys(p), "activating_to_ready_s": mono(p, "ActiveEnterTimestampMonotonic") -
                   mono(p, "InactiveExitTimestampMonotonic"), "ready_at_s": mono(p, "ActiveEnterTimestampMonotonic"),
                   "device": show(DEVICE)["ActiveState"], "watchdog": p.get("WatchdogUSec"), "user": p.get("User"),
                   "start_timeout": p.get("TimeoutStartUSec"),
                   "uid": int(re.search(r"^Uid:\s+(\d+)", status, re.M).group(1)),
                   "cap_eff": re.search(r"^CapEff:\s+(\S+)", status, re.M).group(1), "frames": frames(2.0)}
with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as ctl:  # what `offroad ctl status` asks, without
    ctl.settimeout(30)                                           # its interpreter's start at the guest's speed
    ctl.connect("/run/offroad-pilot/control.sock")
    ctl.sendall(b'{"request": "status"}\n')
    answer = b""
    while not answer.endswith(b"\n"):
        chunk = ctl.recv(65536)
        if not chunk:
            break
        answer += chunk
answer = json.loads(answer)
result["start"]["ctl"] = {"ok": answer.get("ok"), "gate_state": answer["status"].get("gate_state"),
                          "threads": answer["status"].get("threads")}

# 2. the watchdog: the whole process stopped (no pings); systemd kills it WatchdogSec after the last ping it got
p = show()
last_ping = mono(p, "WatchdogTimestampMonotonic")
t_stop = time.monotonic()
os.kill(main, signal.SIGSTOP)
states = []
t, p = wait(lambda p: int(p["NRestarts"]) >= 1 and p["ActiveState"] == "active", 200, "restart", states)
text = journal(UNIT)
result["watchdog"] = {**keys(p), "states": states, "stop_after_last_ping_s": t_stop - last_ping,
                      "kill_after_last_ping_s": mono(p, "ActiveExitTimestampMonotonic") - last_ping,
                      "dead_to_ready_s": mono(p, "ActiveEnterTimestampMonotonic")
                      - mono(p, "InactiveEnterTimestampMonotonic"),
                      "stop_to_ready_s": mono(p, "ActiveEnterTimestampMonotonic") - t_stop,
                      "old_pid": main, "new_pid": int(p["MainPID"]),
                      "stack_dump": "Fatal Python error: Aborted" in text and "Current thread" in text,
                      "reports": sorted(os.listdir(FAILURES)) if os.path.isdir(FAILURES) else [],
                      "hook_ran": "service-report" in journal(HOOK)}
if result["watchdog"]["reports"]:  # ExecStopPost='s report of the kill, written before Restart= started it again
    result["watchdog"]["report"] = json.load(open(os.path.join(FAILURES, result["watchdog"]["reports"][0])))

# 3. the adapter drops out: BindsTo= stops the unit; it comes back (down, as a re-plugged adapter does): the
# device's Wants= starts it again, ExecStartPre brings the link up
t_del = time.monotonic()
subprocess.run(["ip", "link", "del", "vcan0"], check=True)
t, p = wait(lambda p: p["ActiveState"] in ("inactive", "failed"), 60, "stop on drop-out")
result["dropout"] = {**keys(p), "stopped_after_s": t - t_del, "device": show(DEVICE)["ActiveState"]}
time.sleep(2.0)
result["dropout"]["after_2s"] = show()["ActiveState"]
t_add = time.monotonic()
subprocess.run(["ip", "link", "add", "dev", "vcan0", "type", "vcan"], check=True)
t, p = wait(lambda p: p["ActiveState"] in ("active", "failed"), 200, "start on return")
link = subprocess.run(["ip", "-json", "link", "show", "vcan0"], capture_output=True, text=True).stdout
result["return"] = {**keys(p), "ready_after_s": mono(p, "ActiveEnterTimestampMonotonic") - t_add,
                    "device": show(DEVICE)["ActiveState"], "new_pid": int(p["MainPID"]),
                    "link_up": "UP" in json.loads(link)[0]["flags"], "frames": frames(1.0)}

# 4. OnFailure=: systemd 252 starts the hook only when the unit enters "failed" — not between Restart= restarts
# (above) — so here Restart=no for the rest of this boot (a runtime drop-in), and the watchdog once more
os.makedirs(f"/run/systemd/system/{UNIT}.d", exist_ok=True)
open(f"/run/systemd/system/{UNIT}.d/no-restart.conf", "w").write("[Service]\nRestart=no\n")
subprocess.run(["systemctl", "daemon-reload"], check=True)
p = show()
last_ping = mono(p, "WatchdogTimestampMonotonic")
t_stop = time.monotonic()
os.kill(int(p["MainPID"]), signal.SIGSTOP)
t, p = wait(lambda p: p["ActiveState"] == "failed", 60, "failed")
result["failed"] = {**keys(p), "kill_after_last_ping_s": mono(p, "ActiveExitTimestampMonotonic") - last_ping,
                    "dead_after_stop_s": mono(p, "InactiveEnterTimestampMonotonic") - t_stop}
before = set(result["watchdog"]["reports"])
reports, end = [], time.monotonic() + 120
while len(reports) < 2 and time.monotonic() < end:  # ExecStopPost='s, then OnFailure='s
    reports = sorted(set(os.listdir(FAILURES)) - before) if os.path.isdir(FAILURES) else []
    time.sleep(0.2)
hook = show(HOOK)
result["hook"] = {"ActiveState": hook.get("ActiveState"), "Result": hook.get("Result"), "reports": reports,
                  "report_after_s": time.monotonic() - t_stop, "user": hook.get("User")}
for name in reports:  # the hook's: systemd's own words (systemctl show), not ExecStopPost='s variables
    path = os.path.join(FAILURES, name)
    report = json.load(open(path))
    if report["systemd"].get("source") != "ExecStopPost":
        result["hook"]["report"], result["hook"]["report_uid"] = report, os.stat(path).st_uid
print("RESULT " + json.dumps(result))
"""


def test_the_unit_under_systemd_in_the_guest(tmp_path):
    reason = guest_unavailable()
    if reason is not None:
        pytest.skip(f"no user-mode Linux guest here: {reason}")
    reason = systemd_guest_unavailable()
    if reason is not None:
        pytest.fail(f"the guest boots here, but not with systemd: {reason}")
    route = tmp_path / "route.gpx"
    subprocess.run([str(OFFROAD), "vehicle-sim", "--scenario", "base", "--world", "kinematic", "--bus",
                    "virtual:route", "--duration", "0", "--write-route", str(route)], check=True,
                   capture_output=True, timeout=120)
    venv, interpreter = Path(sys.prefix), Path(sys.executable).resolve()
    files = {"/etc/systemd/system/offroad-pilot@.service": (DEPLOY / "offroad-pilot@.service").read_text(),
             "/etc/systemd/system/offroad-pilot-failed@.service":
                 (DEPLOY / "offroad-pilot-failed@.service").read_text(),
             "/etc/offroad-pilot/config.toml": CONFIG, "/etc/offroad-pilot/route.gpx": route.read_text(),
             "/etc/systemd/system/offroad-pilot@.service.d/slow-guest.conf": SLOW_GUEST_DROP_IN,
             "/run/offroad-check/check.py": CHECK}
    if any(home in p.parents for home in HOMES for p in (venv, interpreter)):
        for unit in ("offroad-pilot@.service", "offroad-pilot-failed@.service"):
            files[f"/etc/systemd/system/{unit}.d/protect-home.conf"] = PROTECT_HOME_DROP_IN
    if any(Path("/tmp") in p.parents for p in (venv, interpreter)):
        for unit in ("offroad-pilot@.service", "offroad-pilot-failed@.service"):
            files[f"/etc/systemd/system/{unit}.d/shared-tmp.conf"] = SHARED_TMP_DROP_IN
    result = run_systemd_guest(
        f"exec {sys.executable} /run/offroad-check/check.py\n",
        files=files, symlinks={"/opt/offroad-pilot/.venv": str(venv)}, enable=[UNIT], users=["offroad"],
        traverse=untraversable_dirs([interpreter, venv]), links=["vcan0"], timeout_s=420)
    where = (f"exit {result.returncode}, {result.wall_s:.0f} s\n{result.output[-3000:]}\n--- journal\n"
             f"{result.journal[-5000:]}\n--- console\n{result.boot_log[-4000:]}")
    lines = [line for line in result.output.splitlines() if line.startswith("RESULT ")]
    assert lines and result.ok, where
    r = json.loads(lines[-1][len("RESULT "):])
    console = result.boot_log

    # the boot: sysinit.target with udev, basic.target, the check. Measured "Startup finished" 8–19 s after the
    # kernel started (the init script 4–10 s of it), the check at 9–19 s
    boot = re.search(r"Startup finished in ([\d.]+)s \(kernel\) \+ ([\d.]+)s \(userspace\) = ([\d.]+)s", console)
    assert boot and float(boot.group(3)) < 90.0, where

    # 1. started at boot by WantedBy= the device (enabled), READY at the first try; measured 20–53 s from
    # activating to READY (ExecStartPre's `offroad can-setup`, then `offroad run`: Python's imports at the guest's
    # speed); within TimeoutStartSec (180 s in the guest, SLOW_GUEST_DROP_IN)
    start = r["start"]
    assert r["enabled"] == "enabled" and start["device"] == "active", r
    assert (start["ActiveState"], start["SubState"], start["NRestarts"]) == ("active", "running", "0"), start
    assert start["activating_to_ready_s"] <= 180.0, start
    assert start["StatusText"].startswith("running: route"), start  # STATUS= from the controller
    assert start["user"] == "offroad" and start["uid"] != 0 and int(start["cap_eff"], 16) == 0, start
    assert start["watchdog"] == "2s" and start["start_timeout"] == "3min", start
    # 2 s of vcan0: TRACK_SPEED_CMD every 10 ms (200) and CONTROLLER_HEARTBEAT every 50 ms (40); measured 197–201
    # and 39–40; at least half of them (a loaded host deschedules the whole guest)
    assert start["frames"].get("0x100", 0) >= 100 and start["frames"].get("0x101", 0) >= 20, start
    # real time without capabilities: LimitRTPRIO=50 lets the unprivileged controller take SCHED_FIFO 40 and 45
    ctl = start["ctl"]
    assert ctl["ok"] and ctl["gate_state"] == "DISENGAGED", ctl  # the control socket, in RuntimeDirectory=
    granted = {(t["role"], t["policy"], t["priority"]) for t in ctl["threads"]}
    assert {("control", "fifo", 40), ("can-receive", "fifo", 45)} <= granted, ctl

    # 2. the watchdog. SIGSTOP stops the pinger too: systemd fires WatchdogSec = 2 s after the last ping it got,
    # which came at most one ping interval (WATCHDOG_USEC/2 = 1 s) before the stop: the kill ≤ 2 s after the stop.
    # Measured 2.12–2.49 s after the ping (the guest's scheduling, worse on a loaded host): at most 2 s + 1 s
    # slack. (A loop that stalls while the process runs stops its pings itself: stall_limit_s 0.5 + 1 + 2 = 3.5 s
    # after its last cycle, deploy/offroad-pilot@.service.)
    wd = r["watchdog"]
    assert 2.0 <= wd["kill_after_last_ping_s"] <= 2.0 + 1.0, wd
    assert wd["stop_after_last_ping_s"] <= 1.0 + 0.5, wd  # the pings' 1 s cadence, the same slack halved
    assert f"{UNIT}: Watchdog timeout (limit 2s)!" in console, where
    assert f"{UNIT}: Killing process {wd['old_pid']} (offroad) with signal SIGABRT." in console, where
    assert f"{UNIT}: Failed with result 'watchdog'." in console, where
    assert wd["stack_dump"], wd  # WatchdogSignal=SIGABRT, PYTHONFAULTHANDLER=1: every thread's stack in the journal
    # restarted once, a new process: RestartSec=1 s, then a whole start again (measured 23–72 s)
    assert (wd["ActiveState"], wd["NRestarts"]) == ("active", "1") and wd["new_pid"] != wd["old_pid"], wd
    assert 1.0 <= wd["dead_to_ready_s"] <= 1.0 + 180.0, wd
    # systemd 252 starts no OnFailure= unit between Restart= restarts (only when the unit enters "failed"): the
    # restarted watchdog kill is reported by ExecStopPost= ($SERVICE_RESULT watchdog, SIGABRT)
    assert len(wd["reports"]) == 1, wd
    # EXIT_CODE "killed" ("dumped" where core dumps are on); EXIT_STATUS the signal, SIGABRT
    assert {k: v for k, v in wd["report"]["systemd"].items() if k != "ExitCode"} == {
        "source": "ExecStopPost", "Result": "watchdog", "ExitStatus": "ABRT"}, wd["report"]
    assert wd["report"]["systemd"]["ExitCode"] in ("killed", "dumped"), wd["report"]
    assert wd["report"]["log"]["messages"] > 0, wd["report"]  # the killed run's log, read to its last record
    print(f"OnFailure= after a restarted watchdog kill: hook ran {wd['hook_ran']}; ExecStopPost= report "
          f"{wd['reports']}")

    # 3. the adapter drops out: BindsTo= stops the unit — SIGTERM, a clean exit (not "failed", so no restart) well
    # within TimeoutStopSec=10 (measured 1.1–5.0 s, polled); it comes back down: started again by the device's
    # Wants=, ExecStartPre= brought the link up (measured 19–58 s to READY)
    drop, back = r["dropout"], r["return"]
    assert (drop["ActiveState"], drop["Result"], drop["device"]) == ("inactive", "success", "inactive"), drop
    assert drop["stopped_after_s"] <= 10.0 and drop["after_2s"] == "inactive", drop
    assert (back["ActiveState"], back["SubState"], back["device"]) == ("active", "running", "active"), back
    assert back["link_up"] and back["new_pid"] != wd["new_pid"], back
    assert back["ready_after_s"] <= 180.0 + 5.0, back  # TimeoutStartSec, and udev's event before it
    assert back["frames"].get("0x100", 0) >= 50, back  # 1 s: 100 at 100 Hz (measured 100–101); half, as above

    # 4. OnFailure=: failed for good (Restart=no for the rest of the boot), by the watchdog as in 2; dead once
    # faulthandler has dumped the stacks (measured 2.3–3.9 s after the stop; SIGKILL would follow SIGABRT after
    # TimeoutAbortSec = TimeoutStopSec = 10 s: ≤ 2 + 10 s + slack). The hook's report, written as the offroad
    # user (measured 8.7–17.3 s after the stop; the hook's own TimeoutStartSec=60)
    failed, hook = r["failed"], r["hook"]
    assert (failed["ActiveState"], failed["Result"]) == ("failed", "watchdog"), failed
    assert 2.0 <= failed["kill_after_last_ping_s"] <= 3.0 and failed["dead_after_stop_s"] <= 13.0, failed
    assert len(hook["reports"]) == 2 and hook["report_after_s"] <= 60.0 and hook["report_uid"] == start["uid"], hook
    report = hook["report"]
    assert report["unit"] == UNIT and report["systemd"]["Result"] == "watchdog", report
    assert report["systemd"]["ExecMainStatus"] == "6", report  # SIGABRT
    assert report["log"]["file"].startswith("/var/log/offroad-pilot/") and report["log"]["messages"] > 0, report
    print(f"systemd guest: startup {boot.group(3)} s; READY {start['activating_to_ready_s']:.1f} s after "
          f"activating; watchdog kill {wd['kill_after_last_ping_s']:.2f} s after the last ping, READY again "
          f"{wd['stop_to_ready_s']:.1f} s after the stop; drop-out stop {drop['stopped_after_s']:.1f} s; return "
          f"READY {back['ready_after_s']:.1f} s; report {hook['report_after_s']:.1f} s after the stop; guest "
          f"{result.wall_s:.0f} s in all")
