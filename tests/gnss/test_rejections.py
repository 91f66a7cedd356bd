"""Bad sentences are counted by cause and never raised; the good ones around them still make fixes."""

import math

import numpy as np
import pytest

from sim_bridge.sensors.nmea_sentences import sentence
from tests.gnss.nmea_drive import nmea_stream
from vehicle.gnss import NmeaConfig, NmeaDecoder
from vehicle.gnss.line_framer import LineFramer
from vehicle.gnss.sentence_parser import checksum

MS = 1_000_000
GGA = "GNGGA,060000.00,4003.0000000,N,09436.0000000,E,4,14,0.8,1200.000,M,0.0,M,,"


def causes(decoder):
    s = decoder.stats
    return s.rejected_checksum, s.rejected_parse, s.rejected_truncated, s.rejected_unsupported


def test_each_cause_counted_once(frame):
    good = sentence(GGA)
    assert good[-4:-2] != "00"
    bad_checksum = good[:-4] + "00\r\n"  # the right body, checksum 00
    stream = "".join([
        bad_checksum,                                     # checksum
        good[10:],                                        # truncated: its start was lost
        good[:30] + sentence(GGA.replace("060000", "060001")),  # truncated: its end was lost, the next one whole
        sentence(GGA.replace(",4,14,", ",X,14,")),         # parse: the fix quality is not a number
        sentence("GPGSV,3,1,11,03,03,111,00,04,15,270,00,06,01,010,00,13,06,292,00"),  # unsupported type
        sentence("PUBX,00,060000.00"),                    # unsupported: proprietary
        "$GNGGA,060002.00,4003.0000000,N\r\n",            # truncated: no *hh
    ])
    decoder = NmeaDecoder(NmeaConfig(), frame)
    decoder.feed(stream.encode("ascii"), 0)
    decoder.flush_if_quiet(100 * MS)
    assert causes(decoder) == (1, 1, 3, 2)  # checksum, parse, truncated, unsupported
    s = decoder.stats
    assert s.sentences == 8 and s.accepted == 1 and s.rejected == 7  # 8 lines: the cut one held two
    assert s.fixes == 1 and decoder.take().newest_fix.latitude_deg == pytest.approx(40.05)  # 40° 3' = 40.05°
    assert s.last_rejection.startswith("truncated")


def test_byte_pieces_make_the_same_sentences(frame):
    framer = LineFramer()
    whole = sentence(GGA).encode()
    lines = [line for i in range(0, len(whole), 7) for line in framer.feed(whole[i:i + 7])]  # serial-sized reads
    assert len(lines) == 1 and not lines[0].cut and lines[0].text == whole.rstrip()


def test_overlong_line_is_cut_and_the_next_sentence_survives(frame):
    decoder = NmeaDecoder(NmeaConfig(max_sentence_bytes=100), frame)
    decoder.feed(b"$GPXXX," + b"9" * 200, 0)  # 207 bytes, no line end: cut at 100, the rest dropped
    decoder.feed(b"99\r\n" + sentence(GGA).encode(), 1 * MS)
    decoder.flush_if_quiet(50 * MS)
    assert causes(decoder) == (0, 0, 1, 0) and decoder.stats.fixes == 1


def test_non_ascii_and_talkers(frame):
    decoder = NmeaDecoder(NmeaConfig(accepted_talkers=("GP",)), frame)
    body = GGA.replace("GNGGA", "GPGGA")
    raw = body.encode() + b"\xff"  # a byte no NMEA sentence has, under a checksum that matches it
    bad = b"$" + raw + b"*" + f"{checksum(raw):02X}".encode() + b"\r\n"
    decoder.feed(bad + sentence(GGA).encode() + sentence(body).encode(), 0)  # non-ASCII; talker GN not accepted; good
    decoder.flush_if_quiet(50 * MS)
    assert causes(decoder) == (0, 1, 0, 1) and decoder.stats.fixes == 1


def test_drive_stream_with_corruption(frame, truth):
    """81 epochs of the drive (0 … 8 s at 10 Hz), 4 sentences each (GGA RMC VTG GST; HDT only with a heading):
    every 10th epoch's GGA loses a byte in its body (checksum), every 10th + 5 is cut after 20 bytes."""
    stream = nmea_stream(truth, frame)
    decoder = NmeaDecoder(NmeaConfig(), frame)
    fixes = []
    for k, data in sorted(stream.items()):
        epoch = k // 10
        if epoch % 10 == 0:
            data = data[:12] + data[13:]  # one byte of the GGA's time gone: the checksum no longer matches
        elif epoch % 10 == 5:
            data = data[:20] + b"\r\n" + data[data.index(b"\n") + 1:]  # the GGA cut after 20 bytes
        decoder.feed(data, k * 10 * MS)
        decoder.flush_if_quiet((k + 3) * 10 * MS)
        fixes += decoder.take().fixes
    s = decoder.stats
    assert s.rejected_checksum == 9 and s.rejected_truncated == 8  # epochs 0, 10, …, 80 and 5, 15, …, 75
    assert s.sentences == 81 * 4 == 324 and s.accepted == 324 - 17 == 307
    assert s.epochs_without_gga == 17 and s.fixes == 81 - 17 == 64 == len(fixes)  # RMC VTG GST alone: no fix
    assert all(f.fix_type == 4 and f.satellites == 14 and f.horizontal_std_m == pytest.approx(0.02) for f in fixes)
    assert all(math.isfinite(f.velocity_east_mps) for f in fixes)


def test_seeded_garbage_never_raises(frame, truth):
    """2,000 corrupted copies of drive epochs (seed 7): bytes flipped, dropped, duplicated, line ends
    inserted. Nothing raises; every framed line is accepted or rejected with a cause."""
    rng = np.random.default_rng(7)
    epochs = list(nmea_stream(truth, frame, heading=True).values())
    decoder = NmeaDecoder(NmeaConfig(), frame)
    for i in range(2000):
        data = bytearray(epochs[i % len(epochs)])
        for _ in range(int(rng.integers(1, 6))):
            at = int(rng.integers(0, len(data)))
            action = int(rng.integers(0, 4))
            if action == 0:
                data[at] = int(rng.integers(0, 256))
            elif action == 1:
                del data[at]
            elif action == 2:
                data.insert(at, data[at])
            else:
                data[at:at] = b"\r\n"
        decoder.feed(bytes(data), i * 100 * MS)
        decoder.flush_if_quiet(i * 100 * MS + 50 * MS)
        decoder.take()
    s = decoder.stats
    assert s.sentences == s.accepted + s.rejected and s.rejected > 0 and s.fixes > 0
