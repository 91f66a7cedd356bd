"""`offroad service-report` (the unit's OnFailure= hook): systemd's word on the unit and the newest log's state,
in a report written whole and never over another."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from vehicle.logging.runtime_log import RuntimeLog

OFFROAD = str(Path(sys.executable).with_name("offroad"))


def _report(tmp_path: Path, log_dir: Path, *extra: str, env: dict | None = None
            ) -> tuple[subprocess.CompletedProcess, list[Path]]:
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'[route]\nfile = "r.gpx"\n[log]\ndirectory = "{log_dir}"\n')
    r = subprocess.run([OFFROAD, "service-report", "--unit", "offroad-pilot@can0.service", "--config", str(cfg),
                        "--out", str(tmp_path / "failures"), *extra], capture_output=True, text=True, timeout=120,
                       env=env)
    return r, sorted((tmp_path / "failures").glob("*.json"))


def test_a_report_names_the_units_result_and_the_newest_logs_state(tmp_path):
    logs = tmp_path / "logs"
    log = RuntimeLog(logs, fsync=False)
    for i in range(200):
        log.write_json("/x", "X", {"type": "object"}, {"i": i}, 1_000_000_000 + i * 10_000_000)
    log.close()
    newest = log.files[-1]
    whole = newest.stat().st_size
    with open(newest, "r+b") as f:  # as a kill mid-write leaves it: the end of the file cut off
        f.truncate(whole - 40)
    r, reports = _report(tmp_path, logs)
    assert r.returncode == 0, r.stderr
    assert len(reports) == 1 and reports[0].name.startswith("offroad-pilot@can0.service-")
    report = json.loads(reports[0].read_text())
    assert report["unit"] == "offroad-pilot@can0.service"
    assert report["log"]["file"] == str(newest) and report["log"]["size_bytes"] == whole - 40
    assert report["log"]["state"].startswith("truncated") and report["log"]["messages"] <= 200
    if os.path.isdir("/run/systemd/system"):  # booted with systemd: its own words on the unit
        assert "Result" in report["systemd"]
    else:  # no systemd to ask (a container, a build machine): said, and the report still written
        assert report["systemd"]["error"].startswith(("systemctl show offroad-pilot@can0.service", "no systemctl"))
    assert "offroad service-report: offroad-pilot@can0.service" in r.stdout and str(reports[0]) in r.stdout


def test_a_second_report_never_replaces_the_first_and_a_missing_log_is_said(tmp_path):
    r1, first = _report(tmp_path, tmp_path / "no-logs")
    r2, both = _report(tmp_path, tmp_path / "no-logs")
    assert r1.returncode == r2.returncode == 0
    assert len(first) == 1 and len(both) == 2 and first[0] in both  # the first kept; the second beside it
    texts = [json.loads(p.read_text()) for p in both]
    assert all(t["log"]["error"] == f"no MCAP log in {tmp_path / 'no-logs'}" for t in texts)
    assert not list((tmp_path / "failures").glob(".*.tmp"))  # no temporary left behind


def test_as_exec_stop_post_it_reports_a_stop_that_was_not_a_success_and_nothing_else(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("SERVICE_RESULT", "EXIT_CODE", "EXIT_STATUS")}
    # what systemd hands ExecStopPost= after a watchdog kill (WatchdogSignal=SIGABRT)
    r, reports = _report(tmp_path, tmp_path / "logs", "--stopped",
                         env={**env, "SERVICE_RESULT": "watchdog", "EXIT_CODE": "dumped", "EXIT_STATUS": "ABRT"})
    assert r.returncode == 0 and len(reports) == 1, r.stderr
    assert json.loads(reports[0].read_text())["systemd"] == {"source": "ExecStopPost", "Result": "watchdog",
                                                             "ExitCode": "dumped", "ExitStatus": "ABRT"}
    # a stop asked for (systemctl stop; the adapter gone, BindsTo=): success, no report
    r, after = _report(tmp_path, tmp_path / "logs", "--stopped", env={**env, "SERVICE_RESULT": "success",
                                                                    "EXIT_CODE": "exited", "EXIT_STATUS": "0"})
    assert r.returncode == 0 and after == reports
    # run by hand, without systemd's variables: refused by name
    r, _ = _report(tmp_path, tmp_path / "logs", "--stopped", env=env)
    assert r.returncode == 2 and "no $SERVICE_RESULT" in r.stderr and "Traceback" not in r.stderr


def test_the_reports_default_log_directory_is_the_services():
    # the report reads [log] directory with tomllib alone (fast enough for ExecStopPost=): its default must be
    # the configuration's
    from offroad.commands.service_report import DEFAULT_LOG_DIRECTORY
    from vehicle.logging.runtime_log import LoggingConfig

    assert DEFAULT_LOG_DIRECTORY == LoggingConfig().directory == "/var/log/offroad-pilot"
