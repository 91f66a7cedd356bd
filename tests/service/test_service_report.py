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


def _report(tmp_path: Path, log_dir: Path) -> tuple[subprocess.CompletedProcess, list[Path]]:
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'[route]\nfile = "r.gpx"\n[log]\ndirectory = "{log_dir}"\n')
    r = subprocess.run([OFFROAD, "service-report", "--unit", "offroad-pilot@can0.service", "--config", str(cfg),
                        "--out", str(tmp_path / "failures")], capture_output=True, text=True, timeout=120)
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
