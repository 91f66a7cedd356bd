"""deploy/offroad-pilot.service holds the directives the controller and docs/design.md §5 rely on."""

from __future__ import annotations

from pathlib import Path

UNIT = Path(__file__).resolve().parents[2] / "deploy" / "offroad-pilot.service"


def _directives() -> dict[tuple[str, str], list[str]]:
    section, out = "", {}
    for raw in UNIT.read_text().splitlines():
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


def test_the_can_link_is_brought_up_from_the_configuration_before_start():
    # as root ('+'), with the same configuration file the service runs with: no bitrate or link in the unit
    assert _directives()[("Service", "ExecStartPre")] == [
        "+/opt/offroad-pilot/.venv/bin/offroad can-setup --config /etc/offroad-pilot/config.toml"]
    assert _directives()[("Service", "ExecStart")] == [
        "/opt/offroad-pilot/.venv/bin/offroad run --config /etc/offroad-pilot/config.toml"]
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
