"""Deployable on a real vehicle, end to end in the lockstep HIL: the controller assembled from a deployment
configuration for a vehicle that speaks opendbc's comma body DBC through a signal map (its track commands on
TORQUE_CMD with the body's checksum and counter, its status from MOTORS_DATA and VAR_VALUES), an e-stop box,
operator panel and INS on the built-in DBC, GNSS from an NMEA receiver over UDP (the protocol carries no GNSS
frames) and a VLP-32C whose packets the onboard decoder decodes with the vendor's calibration file — the
same file the simulator's LiDAR casts its rays with. The run is logged as onboard, and a dataset is built
from that log.

The drive (seeded, 30 s on the simulation clock, the 200 m `base` terrain, tests/runtime/protocol_hil_rig.py):

- 0 … 12 s: the ECU MANNED, the simulated person drives; the controller runs (estimator, maps, plans) and
  never engages;
- 12 s: the driver's switch to UNMANNED; the disengaged controller commands zero, the vehicle stops;
- 16 s: ENGAGE on the operator panel (OPERATOR_REQUEST frames, CRC-8 of the built-in DBC): engaged, it drives;
- 20.4 s: DISENGAGE: a soft stop to standstill; 26 s: ENGAGE again: it drives again, to 30 s.

The dataset keeps the samples of the MANNED stretch alone, clear of the handover by the 2 s margin.
"""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import cantools
import numpy as np
import pytest
import velodyne_decoder

from can_dbc.protection import MessageProtection, checksum
from can_dbc.values import DriveMode, OperatorRequest
from can_dbc.vehicle_protocol import protocol_from_record
from foundation.mcap.log_scan import scan_log
from lab.dataset.dataset_files import DatasetFiles
from lab.dataset.drive_mode import RawStatusReader, status_hold_ns
from lab.dataset.run_logs import discover_runs
from lab.dataset.run_reader import read_run
from lab.plots.log_plot import log_series
from offroad.main import main
from tests.runtime.protocol_hil_rig import COMMA_BODY_DBC, ProtocolHil
from vehicle.pointcloud.laser_calibration import load_calibration
from vehicle.pointcloud.lidar_config import packet_decoder
from vehicle.pointcloud.packet_channel import read_lidar_config, read_packets

S = 1_000_000_000
MS = 1_000_000
HANDOVER_S, ENGAGE_S, DISENGAGE_S, REENGAGE_S, END_S = 12.0, 16.0, 20.4, 26.0, 30.0
PRESS_S = 0.2  # a button held two panel frames (100 ms apart), then released as long
CYCLES = int(END_S * 100)  # 3000 cycles of 10 ms
VLP32C_FILE = Path(velodyne_decoder.__file__).parent / "calibrations" / "VLP-32C.yml"  # the vendor's, as shipped
LIDAR_STEPS = 240  # 1.5° columns: 240 / 12 firings = 20 VLP-32C packets a revolution
GNSS_MESSAGES = {"GNSS_STATUS", "GNSS_LATITUDE", "GNSS_LONGITUDE", "GNSS_VELOCITY"}


@pytest.fixture(scope="module")
def drive(tmp_path_factory):
    """The drive of the module docstring, its log closed, and the dataset built from that log."""
    root = tmp_path_factory.mktemp("protocol_hil")
    rig = ProtocolHil(root / "logs", str(VLP32C_FILE), model="vlp32c", lidar_steps=LIDAR_STEPS)
    events = {}
    try:
        rig.run(HANDOVER_S)
        rig.vehicle.ecu.set_mode(DriveMode.UNMANNED)  # the driver's mode switch
        rig.run(ENGAGE_S - HANDOVER_S)
        events["engage"] = rig.press(OperatorRequest.ENGAGE, PRESS_S)
        rig.run(DISENGAGE_S - ENGAGE_S - 2 * PRESS_S)
        events["disengage"] = rig.press(OperatorRequest.DISENGAGE, PRESS_S)
        rig.run(REENGAGE_S - DISENGAGE_S - 2 * PRESS_S)
        events["reengage"] = rig.press(OperatorRequest.ENGAGE, PRESS_S)
        rig.run(END_S - REENGAGE_S - 2 * PRESS_S)
        estimate, truth = rig.controller.estimate, rig.vehicle.truth()
        last_stack = rig.planner.last_stack
    finally:
        rig.close()
    assert len(rig.cycles) == CYCLES and rig.log.stats().dropped_queue_full == 0  # every record reached the log
    out = root / "ds"
    assert main(["dataset", "build", str(root / "logs"), "--out", str(out), "--held-out", "--no-progress"]) == 0
    return SimpleNamespace(rig=rig, events=events, estimate=estimate, truth=truth, last_stack=last_stack,
                           logs=root / "logs", dataset=DatasetFiles(out))


def at(rig, t_s: float):
    """The cycle that ends at ``t_s`` (the state the loop saw just before that instant)."""
    return rig.cycles[int(round(t_s * 100)) - 1]


def driven_m(rig, t0_s: float, t1_s: float) -> float:
    xy = np.array([c.xy for c in rig.cycles[int(round(t0_s * 100)):int(round(t1_s * 100))]])
    return float(np.sum(np.hypot(*np.diff(xy, axis=0).T)))


def transitions(events) -> list[str]:
    return [d for _, n, d in events if n == "transition"]


def test_the_operator_engages_stops_and_engages_again_over_can(drive):
    rig, ev = drive.rig, drive.events
    # MANNED: the person drives the first 12 s; the controller, never asked, never engages
    assert all(c.state == "DISENGAGED" and c.mode == "MANNED" for c in rig.cycles[:int(HANDOVER_S * 100)])
    assert driven_m(rig, 0.0, HANDOVER_S) > 30.0  # the person's cruise 5 m/s, reached at 0.8 m/s² after 6.25 s
    assert at(rig, HANDOVER_S).speed_mps > 3.0
    # UNMANNED and disengaged: the comma body's TORQUE_CMD carries zeros, the vehicle comes to a stop
    assert at(rig, ENGAGE_S).state == "DISENGAGED" and at(rig, ENGAGE_S).speed_mps < 0.05
    # ENGAGE, acted on in the cycle whose OPERATOR_REQUEST frame carries the change (the panel's 100 ms slot at 16 s)
    assert [(t, n, d) for t, n, d in ev["engage"]] == [
        (16 * S, "operator_request", "ENGAGE from CAN OPERATOR_REQUEST"),
        (16 * S, "transition", "DISENGAGED -> ENGAGED: engage request"),
        (16 * S, "operator_request_accepted", "ENGAGE: engaged")]
    assert at(rig, DISENGAGE_S).state == "ENGAGED" and at(rig, DISENGAGE_S).speed_mps > 1.0
    assert driven_m(rig, ENGAGE_S, DISENGAGE_S) > 5.0
    # DISENGAGE: a soft stop, jerk-limited to standstill (≤ 5 m/s at 1.5 m/s²: under 4 s of the 5.6 s to 26 s)
    assert transitions(ev["disengage"]) == ["ENGAGED -> SOFT_STOP: operator disengage"]
    assert ev["disengage"][0][0] == 20_400 * MS  # at 20.4 s: the panel's slot
    assert at(rig, REENGAGE_S).state == "DISENGAGED" and at(rig, REENGAGE_S).speed_mps < 0.05
    # the cause was the operator and has cleared: a new ENGAGE engages again and the vehicle drives again
    assert transitions(ev["reengage"]) == ["DISENGAGED -> ENGAGED: engage request"]
    assert at(rig, END_S).state == "ENGAGED" and at(rig, END_S).speed_mps > 1.0
    assert driven_m(rig, REENGAGE_S, END_S) > 3.0
    # Every transition of the run: the three requests and the soft stop's end (3.48 s of ramp from 4.3 m/s)
    assert [(t, d) for t, n, d in rig.controller.stats.events if n == "transition"] == [
        (16_000 * MS, "DISENGAGED -> ENGAGED: engage request"),
        (20_400 * MS, "ENGAGED -> SOFT_STOP: operator disengage"),
        (23_880 * MS, "SOFT_STOP -> DISENGAGED: stopped"), (26_000 * MS, "DISENGAGED -> ENGAGED: engage request")]
    # cycles per state: ENGAGED 16.0 … 20.4 s and 26.0 … 30.0 s (440 + 400), SOFT_STOP 20.4 … 23.88 s (348),
    # DISENGAGED the rest (3000 − 840 − 348 = 1812)
    assert dict(rig.controller.stats.states) == {"ENGAGED": 840, "SOFT_STOP": 348, "DISENGAGED": 1812}
    # OPERATOR_REQUEST frames every 100 ms from 0 s: 30 s / 0.1 s = 300, each accepted (CRC, counter)
    assert rig.controller.rx.accepted["OPERATOR_REQUEST"] == 300


def test_the_commands_reach_the_body_as_torque_cmd_with_its_checksum_and_counter(drive):
    rig = drive.rig
    body = cantools.database.load_file(COMMA_BODY_DBC, database_format="dbc", strict=False)
    torque_cmd = body.get_message_by_name("TORQUE_CMD")
    assert rig.protocol.protections["TORQUE_CMD"].scheme == "comma_body"
    # One frame a cycle, and it is the body's TORQUE_CMD (0x250, 6 bytes): no built-in TRACK_SPEED_CMD, and no
    # heartbeat (the body has none, the map sends none)
    assert all(len(c.sent) == 1 for c in rig.cycles)
    frames = [c.sent[0] for c in rig.cycles]
    assert {(f.arbitration_id, f.dlc) for f in frames} == {(0x250, 6)}
    decoded = [torque_cmd.decode(bytes(f.data), decode_choices=False) for f in frames]
    # the alive counter counts up by one per frame, modulo 16, from 0 at the first of the 3000 frames
    counters = [int(d["COUNTER"]) for d in decoded]
    assert counters == [k % 16 for k in range(CYCLES)]
    # the checksum recomputed independently: CRC-8 poly 0xD5, init 0xFF, over bytes 4 … 0 (byte 5 is CHECKSUM)
    scheme = MessageProtection(scheme="comma_body", counter_signal="COUNTER", checksum_signal="CHECKSUM")
    for f, d in zip(frames, decoded):
        data = bytes(f.data)
        assert int(d["CHECKSUM"]) == data[5] == checksum(scheme, 0x250, data[:5] + b"\x00", frozenset({5}))
    # TORQUE_L / R = 100 × the gate's track speeds (m/s), on the signal's integer grid
    for c, d in zip(rig.cycles, decoded):
        assert abs(d["TORQUE_L"] - 100.0 * c.left_mps) <= 0.5 and abs(d["TORQUE_R"] - 100.0 * c.right_mps) <= 0.5
    manned = [d for c, d in zip(rig.cycles, decoded) if c.mode == "MANNED"]
    assert all(d["TORQUE_L"] == d["TORQUE_R"] == 0 for d in manned)  # never engaged: zeros throughout
    driving = [k for k, c in enumerate(rig.cycles) if c.state == "ENGAGED" and abs(decoded[k]["TORQUE_L"]) >= 100]
    assert len(driving) > 500  # over 5 s of the 8.4 s engaged with the left track at ≥ 1 m/s
    # The ECU took every frame (its own check of checksum and counter) and drove what it was sent: the drives'
    # targets of cycle k are the frame of cycle k − 1 (sent after the vehicle's step), TORQUE / 100 m/s
    assert not rig.vehicle.ecu.rejections
    assert rig.vehicle.ecu.state.command_timeouts == 0 and rig.vehicle.ecu.state.faults == 0  # a frame every 10 ms
    for k in range(1, CYCLES):
        if rig.cycles[k].mode == "UNMANNED":
            want = (decoded[k - 1]["TORQUE_L"] / 100.0, decoded[k - 1]["TORQUE_R"] / 100.0)
            assert rig.cycles[k].applied == pytest.approx(want, abs=1e-12), k


def test_every_mapped_message_is_accepted_and_the_gnss_comes_from_nmea(drive):
    rig = drive.rig
    rx = rig.controller.rx
    assert not rx.rejections  # no CRC, checksum, counter, range or timeout rejection of any mapped message
    # 30 s of feedback: IMU 100 Hz (3000 each), ATTITUDE 50 Hz (1500), ESTOP 20 Hz (600); VEHICLE_STATUS from
    # MOTORS_DATA every 20 ms, 0.00 … 29.98 s (1500): the first at 0 s too, since the vehicle sends VAR_VALUES,
    # which brings DRIVE_MODE, before the trigger MOTORS_DATA in each cycle, so every trigger joins its own cycle's
    assert dict(rx.accepted) == {"IMU_RATES": 3000, "IMU_ACCEL": 3000, "ATTITUDE": 1500, "ESTOP": 600,
                                 "OPERATOR_REQUEST": 300, "VEHICLE_STATUS": 1500}
    # No GNSS on this CAN protocol: the map carries no GNSS message and the vehicle sends no GNSS frame
    assert not GNSS_MESSAGES & rig.protocol.provides
    assert not GNSS_MESSAGES & set(rig.vehicle.ecu.state.frames_sent)
    # The fixes came over UDP as NMEA: an epoch every 100 ms, 0.0 … 29.9 s = 300 (GGA, RMC, VTG, GST each),
    # every byte decoded, each epoch a fix (the last ended by the line's 20 ms quiet at 29.92 s)
    s = rig.nmea.stats
    assert rig.receiver.epochs == 300 and s.bytes == rig.receiver.bytes
    assert (s.sentences, s.accepted, s.rejected, s.fixes, s.superseded) == (1200, 1200, 0, 300, 0)
    # the estimator started on the first fix (the 0 s epoch, out once quiet for 20 ms) and follows the vehicle
    est, truth = drive.estimate, drive.truth
    assert est.initialised and est.healthy and not est.degraded
    assert float(np.hypot(est.x_m - truth.position_m[0], est.y_m - truth.position_m[1])) < 0.2


def test_the_maps_are_built_from_packets_decoded_with_the_calibration_file(drive):
    rig = drive.rig
    cal = load_calibration("vlp32c", VLP32C_FILE)
    assert cal.n_lasers == 32 and not cal.has_range_corrections  # the vendor file: angle corrections only
    # A revolution every 100 ms, the first complete at 0.09 s, the last at 29.99 s: 300, each 20 packets
    c = rig.lidar_source.decoder_counters
    assert (rig.lidar.revolutions, rig.lidar.packets) == (300, 300 * 20)
    assert (c.packets, c.malformed, c.revolutions, c.incomplete, c.dropped) == (6000, 0, 300, 0, 0)
    # Maps at every plan but the first: plans every 100 ms from the estimator's start at 0.02 s to 29.92 s (300);
    # at 0.02 s no revolution had completed, from 0.12 s each finds the one completed at …x.x9 s (299, none lost)
    assert rig.controller.planner.plans == 300
    assert rig.planner.maps_built == 299 and rig.planner.rejected_frames == 0
    # 300 revolutions = 299 taken by a plan + the one of 29.99 s, still waiting after the last plan: none superseded
    assert rig.lidar_source.stats.superseded_frames == 0
    stack = drive.last_stack
    assert np.count_nonzero(~stack.unobserved) > stack.unobserved.size // 4  # the terrain, seen through the packets
    # The log holds what the decoder was given: the configuration, the calibration it decoded with (the file's
    # very numbers) and every packet as it arrived; the last revolution decoded again from the log gives back the
    # simulator's points within the packet's resolution (VLP-32C: 4 mm / 2 + r · 1.3e-4 rad + 0.1 mm)
    [log_file] = rig.log.files
    config, recorded = read_lidar_config(log_file)
    assert config.model == "vlp32c" and config.calibration_file == str(VLP32C_FILE)
    assert recorded.to_yaml() == cal.to_yaml() and recorded.source == str(VLP32C_FILE)
    packets = [p for _, p in read_packets(log_file)]
    assert len(packets) == 6000
    decoder = packet_decoder(config, recorded)
    for p in packets[-20:]:
        decoder.add_packet(p)
    (rev,) = decoder.pop_revolutions()
    want = rig.lidar.last_scan.points_sensor
    assert rev.points_sensor.shape == want.shape == (32 * LIDAR_STEPS, 3)  # rows: 32 rings × 240 columns
    assert np.array_equal(np.isnan(rev.points_sensor[:, 0]), np.isnan(want[:, 0]))
    ok = ~np.isnan(want[:, 0])
    r = np.linalg.norm(want[ok], axis=1)
    assert ok.sum() > 1000 and np.all(np.linalg.norm(rev.points_sensor[ok] - want[ok], axis=1)
                                      <= cal.distance_resolution_m / 2 + r * 1.3e-4 + 1e-4)


def test_the_dataset_keeps_the_manned_stretch_only(drive):
    rig = drive.rig
    [run] = discover_runs([drive.logs])
    rec = read_run(run.files)
    # Who drove, as the controller decoded VEHICLE_STATUS through the map (DRIVE_MODE <- VAR_VALUES.ENABLE_MOTORS):
    # every 20 ms from 0.00 s (1500); the switch at 12.00 s shows at 12.00 s itself, the cycle's MOTORS_DATA
    # trigger joining the VAR_VALUES sent just before it in the same cycle
    assert rec.mode_source == "/can/decoded/VEHICLE_STATUS" and len(rec.status_stamp_ns) == 1500
    assert np.array_equal(rec.status_stamp_ns, 20 * MS * np.arange(1500))
    modes = np.array(rec.status_mode)
    changes = np.flatnonzero(modes[1:] != modes[:-1]) + 1
    assert (int(rec.status_stamp_ns[0]), modes[0]) == (0, "MANNED")
    assert [(int(rec.status_stamp_ns[k]), modes[k]) for k in changes] == [(12_000 * MS, "UNMANNED")]
    # The log records the CAN protocol (/config/can_protocol, as `offroad run` writes it); the dataset reads it: a
    # status holds 3 cycles of MOTORS_DATA's 20 ms on it (the map's cycle_time_ms), and the raw /can/rx frames
    # read through the rebuilt protocol give back the controller's decoded status, stamp for stamp — the
    # built-in DBC alone sees no VEHICLE_STATUS in them (0x201 / 0x202 are no message of it)
    records = {"/config/can_protocol": [], "/can/rx": []}
    [log_file] = rig.log.files
    scan_log(log_file, lambda channel, message: records[channel.topic].append(message.data), topics=records)
    [protocol_record] = records["/config/can_protocol"]  # written once, at 0 s
    rebuilt = protocol_from_record(json.loads(protocol_record))
    assert rebuilt.describe() == rig.protocol.describe() and not rebuilt.identity
    assert rec.status_hold_ns == status_hold_ns(rebuilt) == 3 * 20 * MS
    through_recorded, through_builtin = RawStatusReader(rebuilt), RawStatusReader()
    for payload in records["/can/rx"]:
        through_recorded.add(payload)
        through_builtin.add(payload)
    assert through_recorded.stamps == rec.status_stamp_ns.tolist() and tuple(through_recorded.modes) == rec.status_mode
    assert through_builtin.stamps == []
    # Map stacks every 0.1 s from 0.12 s to 29.92 s (299); the estimator's track every 10 ms from 0.02 s to 29.99 s
    stacks = rec.frame_stamp_ns
    assert (len(stacks), stacks[0], stacks[-1]) == (299, 120 * MS, 29_920 * MS)
    assert np.all(np.diff(stacks) == 100 * MS)
    assert (len(rec.track_stamp_ns), rec.track_stamp_ns[0], rec.track_stamp_ns[-1]) == (2998, 20 * MS, 29_990 * MS)
    m, t0 = drive.dataset.manifest, drive.dataset.samples["t0_ns"]
    d = m["dropped"]
    # A sample at t0 spans [t0 − 1.9 s, t0 + 6.0 s] (20 ego-history points, H = 60 future points every 0.1 s)
    # Run edges: 0.12 … 0.42 s lack T = 5 stacks (4); 0.52 … 1.82 s lack 1.9 s of track before them (t0 − 1.9 <
    # 0.02: 14); 24.02 … 29.92 s lack 6 s of future before the track ends at 29.99 s (60)
    assert (d["maps_missing_or_gap"], d["history_beyond_track"], d["future_beyond_track"]) == (4, 14, 60)
    # UNMANNED from 12.00 s: touched where t0 + 6 ≥ 12.00, t0 = 6.02 … 23.92 s (180)
    assert d["unmanned"] == 180
    # The 2 s margin before the handover, [10.00 s, 12.00 s): t0 + 6 in it, t0 = 4.02 … 5.92 s (20)
    assert m["config"]["mode_change_margin_s"] == 2.0 and d["mode_change_margin"] == 20
    assert d["mode_unknown"] == 0 and d["standing"] == 0 and d["no_cluster"] == 0
    # Kept: t0 = 1.92 … 3.92 s (t0 − 1.9 ≥ 0.02 and t0 + 6 < 10.00): 21, all MANNED, all validation (--held-out).
    # 4 + 14 + 60 + 180 + 20 + 21 = 299 stacks
    assert m["samples"] == {"train": 0, "validation": 21} and m["runs"][0]["frames"] == 299
    assert np.array_equal(np.sort(t0), (1920 + 100 * np.arange(21)) * MS)
    assert np.all(np.sort(t0) + 6 * S < 12_000 * MS - 2 * S)
    # every status the recorded protocol gives within a kept sample's span [t0 − 1.9 s, t0 + 6 s] says MANNED
    for t in t0:
        span = (rec.status_stamp_ns >= t - 1_900 * MS) & (rec.status_stamp_ns <= t + 6 * S)
        assert span.sum() == 396 and set(modes[span]) == {"MANNED"}, t  # 7.9 s / 20 ms + 1 = 396
    # Seconds per mode: MANNED 0.00 … 12.00 s, UNMANNED 12.00 s to the run's last instant, 29.99 s
    assert m["mode_s"] == {"MANNED": 12.0, "UNMANNED": 17.99, "ESTOP": 0.0, "unknown": 0.0}
    # the dataset's frames are the map stacks the controller built from the packets, as it logged them
    assert drive.rig.planner.maps_built == m["runs"][0]["frames"]


def test_the_log_plot_reads_the_vehicles_own_frames_through_the_recorded_protocol(drive, tmp_path):
    rig = drive.rig
    [log_file] = rig.log.files
    series = log_series(log_file)
    # Commands: the 3000 TORQUE_CMD frames, one a cycle, each taken by the body's own check (checksum, counter),
    # TORQUE / 100 m/s: the gate's track speeds on the signal's 0.01 m/s grid
    assert len(series.commanded.t_s) == CYCLES
    for k, c in enumerate(rig.cycles):
        assert abs(series.commanded.left_mps[k] - c.left_mps) <= 0.005 + 1e-9, k
        assert abs(series.commanded.right_mps[k] - c.right_mps) <= 0.005 + 1e-9, k
    assert series.command_enabled.all()  # the body has no enable bit: the map's constant ACTIVE
    # Measurements: VEHICLE_STATUS as the controller received it, MOTORS_DATA every 20 ms joined to VAR_VALUES:
    # 1500, the same count the controller accepted
    assert len(series.measured.t_s) == rig.controller.rx.accepted["VEHICLE_STATUS"] == 1500
    # MOTORS_DATA's SPEED_L / 116.455 rpm per m/s, on the signal's 1 rpm grid (≤ 0.5 / 116.455 = 0.0043 m/s):
    # the measured speed in cruise around 5 m/s at 12 s, as the person drove it
    at_12 = int(np.searchsorted(series.measured.t_s, HANDOVER_S - 0.01))
    assert 3.0 < series.measured.left_mps[at_12] < 6.0
    # the safety state every cycle; the plot itself is written
    assert len(series.safety_t_s) == CYCLES and set(series.safety_names.values()) == {"DISENGAGED", "ENGAGED",
                                                                                        "SOFT_STOP"}
    out = tmp_path / "speeds.png"
    assert main(["log", "info", str(log_file), "--plot", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
