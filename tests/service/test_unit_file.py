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


def test_can0_is_brought_up_at_500_kbit_before_start():
    pre = _directives()[("Service", "ExecStartPre")]
    assert "+/usr/sbin/ip link set can0 type can bitrate 500000 restart-ms 100" in pre
    assert pre[-1] == "+/usr/sbin/ip link set can0 up"
    assert _directives()[("Service", "ExecStart")] == [
        "/opt/offroad-pilot/.venv/bin/offroad run --config /etc/offroad-pilot/config.toml"]


def test_sandbox_leaves_can_and_the_log_directory_usable():
    d = _directives()
    assert d[("Service", "User")] == ["offroad"] and d[("Service", "ProtectSystem")] == ["strict"]
    assert "AF_CAN" in d[("Service", "RestrictAddressFamilies")][0].split()
    assert d[("Service", "LogsDirectory")] == ["offroad-pilot"]  # /var/log/offroad-pilot, owned by the user
    assert "/var/log/offroad-pilot" in d[("Service", "ReadWritePaths")][0].split()
    assert d[("Service", "CPUSchedulingPolicy")] == ["rr"]
