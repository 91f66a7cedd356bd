"""`offroad log info` and `offroad log export` on closed and killed files."""

from __future__ import annotations

import can
import pytest

from offroad.main import main
from vehicle.logging.runtime_log import RuntimeLog

T0_NS = 2_000_000_000
FIXED_WALL_NS = 1_736_942_400_000_000_000  # 2025-01-15T12:00:00Z, paired with monotonic T0_NS


def _frames():
    """tx at 100 Hz (10 ms), rx at 50 Hz (20 ms, offset 5 ms), for 1 s: (direction, time, id, data, extended)."""
    tx = [("tx", T0_NS + k * 10_000_000, 0x101, bytes([k, 0xA5]), False) for k in range(100)]
    rx = [("rx", T0_NS + 5_000_000 + k * 20_000_000, 0x18FF0010, bytes([k, 1, 2, 3, 4, 5, 6, 7]), True)
          for k in range(50)]
    return tx, rx


@pytest.fixture
def closed_log(tmp_path):
    log = RuntimeLog(tmp_path, fsync=False, wall_clock_ns=lambda: FIXED_WALL_NS, monotonic_ns=lambda: T0_NS)
    tx, rx = _frames()
    for direction, t, can_id, data, ext in tx + rx:  # all tx first, then all rx: not in time order in the file
        log.write_can_frame(can.Message(arbitration_id=can_id, is_extended_id=ext, data=data, channel="can0"),
                            direction, t)
    log.write_decoded("VEHICLE_STATUS", {"speed_mps": 1.0}, 3, T0_NS)
    assert log.close()
    return log.files[0]


def _table(out: str) -> dict[str, list[str]]:
    return {line.split()[0]: line.split() for line in out.splitlines() if line.startswith("  /")}


def test_info_on_a_closed_file(closed_log, capsys):
    assert main(["log", "info", str(closed_log)]) == 0
    out = capsys.readouterr().out
    assert "state:     complete (closed by its writer, with summary)" in out
    assert "messages:  151" in out  # 100 tx + 50 rx + 1 decoded
    assert "start:     2.000000 s (log time)  2025-01-15T12:00:00.000000Z UTC" in out
    # last tx at 2 s + 99 × 10 ms = 2.99 s; last rx at 2.005 + 49 × 20 ms = 2.985 s → end 2.99 s
    assert "end:       2.990000 s" in out and "duration:  0.990 s" in out
    table = _table(out)
    # rate = (count − 1) / span: tx 99 / 0.99 s = 100 Hz, rx 49 / 0.98 s = 50 Hz
    assert table["/can/tx"] == ["/can/tx", "100", "100.00", "json", "offroad.CanFrame"]
    assert table["/can/rx"] == ["/can/rx", "50", "50.00", "json", "offroad.CanFrame"]
    assert table["/can/decoded/VEHICLE_STATUS"] == ["/can/decoded/VEHICLE_STATUS", "1", "-", "json",
                                                    "offroad.CanDecoded"]


def test_info_on_a_killed_file(killed_log, capsys):
    assert main(["log", "info", str(killed_log.path)]) == 0
    out = capsys.readouterr().out
    assert "complete without summary (writer did not close: read by scanning)" in out
    row = _table(out)["/can/tx"]
    count = int(row[1])
    assert count >= killed_log.written_before_kill
    assert row[2] == "1000.00"  # frames 1 ms apart in log time: (count − 1) / ((count − 1) ms) = 1000 Hz
    assert f"messages:  {count}" in out and "start:     1.000000 s" in out


def test_info_on_a_file_cut_mid_record_reports_truncation(closed_log, tmp_path, capsys):
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(closed_log.read_bytes()[:-200])  # into the summary: the data section is whole
    assert main(["log", "info", str(cut)]) == 0
    out = capsys.readouterr().out
    assert "state:     truncated" in out and "messages:  151" in out


def _expected_in_time_order():
    tx, rx = _frames()
    return sorted(tx + rx, key=lambda f: f[1])


def test_export_candump_reads_back_in_time_order(closed_log, tmp_path, capsys):
    out = tmp_path / "run.log"
    assert main(["log", "export", str(closed_log), "--format", "candump", "--out", str(out)]) == 0
    assert "wrote 150 CAN frames" in capsys.readouterr().out
    back = list(can.io.CanutilsLogReader(out))
    expected = _expected_in_time_order()
    assert [(m.arbitration_id, bytes(m.data), m.is_extended_id, m.is_rx) for m in back] == \
        [(can_id, data, ext, d == "rx") for d, _, can_id, data, ext in expected]
    # timestamps: UTC through the clock pair (log time T0 = 12:00:00 UTC), microsecond precision of the format
    for m, (_, t, *_rest) in zip(back, expected):
        assert m.timestamp == pytest.approx((FIXED_WALL_NS + t - T0_NS) / 1e9, abs=1e-6)
    assert all(m.channel == "can0" for m in back)


def test_export_asc_reads_back_in_time_order(closed_log, tmp_path):
    out = tmp_path / "run.asc"
    assert main(["log", "export", str(closed_log), "--format", "asc", "--out", str(out)]) == 0
    back = list(can.ASCReader(out))
    expected = _expected_in_time_order()
    assert [(m.arbitration_id, bytes(m.data), m.is_extended_id, m.is_rx) for m in back] == \
        [(can_id, data, ext, d == "rx") for d, _, can_id, data, ext in expected]
    # ASC times are relative to the first frame: frame k at (t_k − T0) s
    assert [round(m.timestamp, 6) for m in back] == [round((t - T0_NS) / 1e9, 6) for _, t, *_ in expected]


def test_export_of_a_killed_file(killed_log, tmp_path):
    out = tmp_path / "killed.log"
    assert main(["log", "export", str(killed_log.path), "--format", "candump", "--out", str(out)]) == 0
    back = list(can.io.CanutilsLogReader(out))
    assert len(back) >= killed_log.written_before_kill
    assert [int.from_bytes(m.data, "little") for m in back] == list(range(len(back)))  # frame i carries i


def test_errors_name_the_file(tmp_path, capsys):
    missing = tmp_path / "none.mcap"
    assert main(["log", "info", str(missing)]) == 2
    assert f"{missing}: no such file" in capsys.readouterr().err
    text = tmp_path / "notes.txt"
    text.write_text("not a log")
    assert main(["log", "export", str(text), "--format", "asc", "--out", str(tmp_path / "o.asc")]) == 2
    assert f"{text}: not an MCAP file" in capsys.readouterr().err
    log = RuntimeLog(tmp_path / "nocan", fsync=False)
    log.write_json("/state", "S", {}, {"x": 1}, 1)
    assert log.close()
    assert main(["log", "export", str(log.files[0]), "--format", "candump", "--out", str(tmp_path / "o.log")]) == 2
    assert f"{log.files[0]}: no CAN frames" in capsys.readouterr().err
    assert not (tmp_path / "o.log").exists()  # refused before writing
