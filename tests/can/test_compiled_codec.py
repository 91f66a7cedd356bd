"""The compiled codec (can_dbc/compiled_codec.py) against cantools itself: on seeded random frames of every
message of the built-in DBC and of opendbc's DBCs (tests/data/third_party/opendbc/), the compiled decode gives
cantools' raw values and scaled values (value and type), and the compiled encode of those values gives
cantools' bytes. The packer and the parser, which run on it, are then checked through their own tests."""

from __future__ import annotations

import random
from pathlib import Path

import cantools
import pytest

from can_dbc.compiled_codec import CompiledMessage
from can_dbc.database import load_database

OPENDBC = Path(__file__).resolve().parents[1] / "data" / "third_party" / "opendbc"
FRAMES_PER_MESSAGE = 100


def _databases():
    yield "builtin", load_database()
    for path in sorted(OPENDBC.glob("*.dbc")):
        yield path.name, cantools.database.load_file(path, strict=False)


def _cantools_decodes(m) -> bool:
    try:
        m.decode(bytes(m.length), decode_choices=False, scaling=False)
    except cantools.database.errors.DecodeError:
        return False
    return True


def _compilable(db):
    """The plain messages cantools decodes (a few of GM's have group signals over their parts' bits)."""
    return [m for m in db.messages if not m.is_multiplexed() and not any(s.is_float for s in m.signals)
            and _cantools_decodes(m)]


def test_a_message_cantools_cannot_decode_is_refused_by_name():
    """Where cantools refuses a frame because signals share bits, the compiled codec refuses the message."""
    db = cantools.database.load_file(OPENDBC / "gm_global_a_lowspeed_1818125.dbc", strict=False)
    refused = [m for m in db.messages if not m.is_multiplexed() and not _cantools_decodes(m)]
    assert refused  # GM's DBC has such messages (e.g. its *_LS group signals)
    for m in refused:
        with pytest.raises(ValueError, match=f"DBC message {m.name}: signal .* overlaps"):
            CompiledMessage(m)


@pytest.mark.parametrize("name,db", list(_databases()), ids=lambda v: v if isinstance(v, str) else "")
def test_compiled_decode_and_encode_equal_cantools_on_random_frames(name, db):
    rng = random.Random(20240611)
    messages = _compilable(db)
    assert messages, name  # every DBC here has plain messages to check
    frames = 0
    for m in messages:
        compiled = CompiledMessage(m)
        for _ in range(FRAMES_PER_MESSAGE):
            data = bytes(rng.getrandbits(8) for _ in range(m.length))
            want_raw = m.decode(data, decode_choices=False, scaling=False)
            got_raw = compiled.decode_raw(data)
            assert got_raw == want_raw, (name, m.name, data.hex())
            for c in compiled.signals:
                r = got_raw[c.name]
                want = m.get_signal_by_name(c.name).conversion.raw_to_scaled(r, decode_choices=False)
                got = r if c.scale is None else r * c.scale + c.offset
                assert got == want and type(got) is type(want), (name, m.name, c.name, r)
            physical = m.decode(data, decode_choices=False, scaling=True)
            assert compiled.encode(physical) == m.encode(physical, scaling=True, padding=False, strict=False), (
                name, m.name, data.hex())
            frames += 1
    # 100 frames for each message: e.g. the built-in DBC's 17 messages give 1700 frames
    assert frames == FRAMES_PER_MESSAGE * len(messages)


def test_the_checked_dbcs_hold_both_byte_orders_and_signed_signals():
    """The random frames above exercise every kind of layout: Intel and Motorola signals, signed ones, and
    signals that cross byte boundaries (so the sawtooth numbering is really tested)."""
    kinds = set()
    for _, db in _databases():
        for m in _compilable(db):
            for s in m.signals:
                kinds.add(s.byte_order)
                if s.is_signed:
                    kinds.add("signed")
                if s.length > 8 or (s.start % 8) + s.length > 8:
                    kinds.add("multi-byte")
    assert kinds == {"little_endian", "big_endian", "signed", "multi-byte"}  # all four kinds occur


def test_a_signal_outside_its_frame_is_refused_by_name():
    sig = cantools.database.can.Signal("WIDE", start=60, length=8, byte_order="little_endian")
    msg = cantools.database.can.Message(0x123, "SHORT", 8, [sig], strict=False)
    with pytest.raises(ValueError, match="signal WIDE .*does not fit 8 bytes"):
        CompiledMessage(msg)
