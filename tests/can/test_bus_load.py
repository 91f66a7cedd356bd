"""Worst-case bus load from the DBC cycle times."""

import pytest

from can_dbc.bus_load import bus_load_fraction, message_loads, worst_case_frame_bits


def test_worst_case_frame_bits():
    assert worst_case_frame_bits(8) == 135  # 8·8 + 47 + ⌊(34 + 64 − 1) / 4⌋ = 64 + 47 + 24
    assert worst_case_frame_bits(0) == 55  # 47 + ⌊33 / 4⌋ = 47 + 8
    assert worst_case_frame_bits(8, extended_id=True) == 160  # 64 + 67 + ⌊117 / 4⌋ = 64 + 67 + 29
    with pytest.raises(ValueError, match="0..8"):
        worst_case_frame_bits(9)


def test_bus_load_of_the_protocol(db):
    loads = {m.name: m for m in message_loads(db)}
    assert loads["TRACK_SPEED_CMD"].frames_per_s == 100.0 and loads["GNSS_STATUS"].frames_per_s == 10.0
    # frames/s: ESTOP 20 + OPERATOR_REQUEST 10 + CMD 100 + HB 20 + STATUS 50 + IMU 100 + 100 + ATT 50
    # + GNSS 4 × 10 = 490; 490 × 135 bits = 66 150 bit/s; / 500 000 = 13.23 %.
    assert sum(m.frames_per_s for m in loads.values()) == 490.0
    assert bus_load_fraction(db) == pytest.approx(0.1323)
