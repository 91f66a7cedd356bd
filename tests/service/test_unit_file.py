"""deploy/offroad-pilot@.service (the instance: the CAN link) and its OnFailure= hook hold the directives the
controller and docs/design.md §5 rely on, and systemd itself accepts them (``systemd-analyze verify``)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

DEPLOY = Path(__file__).resolve().parents[2] / "deploy"
UNIT = DEPLOY / "offroad-pilot@.service"
HOOK = DEPLOY / "offroad-pilot-failed@.service"
OFFROAD = str(Path(sys.executable).with_name("offroad"))


def _directives(unit: Path = UNIT) -> dict[tuple[str, str], list[str]]:
    section, out = "", {}
    for raw in unit.read_text().splitlines():
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if line.startswith("["):
            section = line.strip("[]")
            continue
        key, _, value = line.partition("=")
        out.setdefault((section, key), []).append(value)
    return out


def test_notify_watchdog_and_restart():
    d = _directives()
    assert d[("Service", "Type")] == ["notify"] and d[("Service", "NotifyAccess")] == ["main"]
    assert d[("Service", "WatchdogSec")] == ["2"]  # ServiceConfig.stall_limit_s = 0.5 s is below it
    assert d[("Service", "Restart")] == ["on-failure"] and d[("Service", "RestartSec")] == ["1"]
    assert ("Unit", "StartLimitBurst") in d  # a [Unit] option: in [Service] systemd would ignore it
    # start to READY: 4.4 s at most as shipped, 11.7 s with a library's orders computed, on a loaded machine
    # (bench/bench_start.py); the timeout holds the slowest 2.5 times: 30 s ≥ 2.5 × 11.7 = 29.3 s
    assert d[("Service", "TimeoutStartSec")] == ["30"]


def test_the_can_link_is_brought_up_from_the_configuration_before_start():
    # as root ('+'), with the same configuration file the service runs with: no bitrate or link in the unit
    # --channel %i: the instance's link must be the configuration's (refused otherwise, see below)
    assert _directives()[("Service", "ExecStartPre")] == [
        "+/opt/offroad-pilot/.venv/bin/offroad can-setup --config /etc/offroad-pilot/config.toml --channel %i"]
    assert _directives()[("Service", "ExecStart")] == [
        "/opt/offroad-pilot/.venv/bin/offroad run --config /etc/offroad-pilot/config.toml --channel %i"]
    assert not any("bitrate" in v or "can0" in v for v in _directives()[("Service", "ExecStartPre")])


def test_can_setup_commands_follow_the_configuration(tmp_path):
    from offroad.main import main

    cfg = tmp_path / "c.toml"
    cfg.write_text('[can]\nchannel = "can1"\nbitrate = 250000\nrestart_ms = 200\n[route]\nfile = "r.gpx"\n')
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["can-setup", "--config", str(cfg), "--print", "--kind", "can"]) == 0
    assert out.getvalue().splitlines() == [
        "/usr/sbin/ip link set can1 down    # may fail: the link may be down already",
        "/usr/sbin/ip link set can1 type can bitrate 250000 restart-ms 200",
        "/usr/sbin/ip link set can1 up"]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["can-setup", "--config", str(cfg), "--print", "--kind", "vcan"]) == 0
    assert out.getvalue().splitlines() == ["/usr/sbin/ip link set can1 up"]  # vcan has no bitrate
    bad = tmp_path / "bad.toml"
    bad.write_text('[can]\nchannel = "can0; reboot"\n[route]\nfile = "r.gpx"\n')
    assert main(["can-setup", "--config", str(bad), "--print"]) == 2  # refused by name, nothing run


def test_the_control_socket_lives_in_the_units_runtime_directory():
    d = _directives()
    assert d[("Service", "RuntimeDirectory")] == ["offroad-pilot"] and d[("Service", "RuntimeDirectoryMode")] == ["0750"]


def test_sandbox_leaves_can_and_the_log_directory_usable():
    d = _directives()
    assert d[("Service", "User")] == ["offroad"] and d[("Service", "ProtectSystem")] == ["strict"]
    assert "AF_CAN" in d[("Service", "RestrictAddressFamilies")][0].split()
    assert d[("Service", "LogsDirectory")] == ["offroad-pilot"]  # /var/log/offroad-pilot, owned by the user
    assert "/var/log/offroad-pilot" in d[("Service", "ReadWritePaths")][0].split()



def test_the_unit_grants_real_time_limits_and_sets_no_policy_of_its_own():
    # the code sets each thread's policy ([realtime]); a unit policy would put every thread at the loop's
    d = _directives()
    assert ("Service", "CPUSchedulingPolicy") not in d and ("Service", "CPUSchedulingPriority") not in d
    assert d[("Service", "LimitRTPRIO")] == ["50"]  # ≥ the example config's receive priority 45
    assert d[("Service", "LimitMEMLOCK")] == ["infinity"]  # [realtime] lock_memory = true (mlockall)


def test_bound_to_its_adapter_and_started_again_when_it_returns():
    d = _directives()
    # stops when the adapter's network device goes away; WantedBy= the device: started when it appears
    assert d[("Unit", "BindsTo")] == d[("Unit", "After")] == ["sys-subsystem-net-devices-%i.device"]
    assert d[("Install", "WantedBy")] == ["sys-subsystem-net-devices-%i.device"]
    assert d[("Unit", "OnFailure")] == ["offroad-pilot-failed@%n.service"]
    # OnFailure= runs only when the unit fails for good (systemd 252, tests/test_systemd_guest.py): every stop
    # that was not a success — a watchdog kill that Restart= then restarts — is reported by ExecStopPost=
    assert d[("Service", "ExecStopPost")] == [
        "/opt/offroad-pilot/.venv/bin/offroad service-report --unit %n --config /etc/offroad-pilot/config.toml "
        "--out /var/lib/offroad-pilot/failures --stopped"]


def test_the_failure_hook_reports_with_the_services_configuration():
    d = _directives(HOOK)
    assert d[("Service", "Type")] == ["oneshot"] and d[("Service", "User")] == ["offroad"]
    assert d[("Service", "ExecStart")] == [
        "/opt/offroad-pilot/.venv/bin/offroad service-report --unit %i --config /etc/offroad-pilot/config.toml "
        "--out /var/lib/offroad-pilot/failures"]


def test_systemd_accepts_both_units_instantiated(tmp_path):
    # systemd-analyze verify loads each unit as systemd would and prints every unknown key, bad value or missing
    # executable; the install paths point at this checkout's offroad, so silence means all of it is valid
    analyze = shutil.which("systemd-analyze")
    assert analyze, "systemd-analyze (systemd) is needed to verify the units"
    for unit, instance in ((UNIT, "offroad-pilot@can0.service"),
                           (HOOK, "offroad-pilot-failed@offroad-pilot@can0.service.service")):
        (tmp_path / unit.name).write_text(unit.read_text().replace("/opt/offroad-pilot/.venv/bin/offroad", OFFROAD))
        r = subprocess.run([analyze, "verify", str(tmp_path / instance)], capture_output=True, text=True, timeout=60)
        assert r.returncode == 0 and not (r.stdout + r.stderr).strip(), (instance, r.stdout, r.stderr)


def test_a_unit_for_another_link_than_the_configured_one_is_refused(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text('[can]\nchannel = "can0"\n[route]\nfile = "r.gpx"\n')
    for command in (["can-setup", "--config", str(cfg), "--print"], ["run", "--config", str(cfg)]):
        r = subprocess.run([OFFROAD, *command, "--channel", "can1"], capture_output=True, text=True, timeout=120)
        assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
        assert "the unit is for CAN link 'can1' (offroad-pilot@can1)" in r.stderr and "channel = 'can0'" in r.stderr
