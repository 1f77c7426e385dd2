"""Telemetry codec: CRC, COBS, frames, the streaming decoder, and a fuzz of corruptions."""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bvq.telemetry import cobs, codec, crc, fields
from bvq.telemetry.fields import FLAG_TX_OVERFLOW, MESSAGES, TELEMETRY


def random_values(m: fields.Message, rng: random.Random) -> dict[str, int]:
    return {f.name: rng.randint(f.lo, f.hi) for f in m.fields}


def values_st(m: fields.Message):
    return st.fixed_dictionaries({f.name: st.integers(f.lo, f.hi) for f in m.fields})


def test_crc_is_ccitt_false():
    assert crc.NAME == "CRC-16/CCITT-FALSE"
    assert crc.crc16(b"123456789") == 0x29B1 == crc.CHECK
    assert crc.crc16(b"") == 0xFFFF


@given(st.binary(max_size=300))
def test_cobs_roundtrip_has_no_zero(data):
    e = cobs.encode(data)
    assert 0 not in e
    assert cobs.decode(e) == data


def test_cobs_known_vectors():  # from the COBS paper / Wikipedia examples
    assert cobs.encode(b"\x00") == b"\x01\x01"
    assert cobs.encode(b"\x00\x00") == b"\x01\x01\x01"
    assert cobs.encode(b"\x11\x22\x00\x33") == b"\x03\x11\x22\x02\x33"
    assert cobs.encode(b"\x11\x00\x00\x00") == b"\x02\x11\x01\x01\x01"


@pytest.mark.parametrize("m", MESSAGES, ids=lambda m: m.name)
def test_frame_roundtrip_and_sizes(m):
    rng = random.Random(m.type_id)
    for _ in range(200):
        v = random_values(m, rng)
        w = codec.encode(m, v)
        assert len(w) == m.frame_size
        assert w[0] == 0 and w[-1] == 0 and 0 not in w[1:-1]
        p = codec.decode(w)
        assert p.message is m and p.values == v


def test_pack_refuses_bad_values():
    v = {f.name: 0 for f in TELEMETRY.fields}
    with pytest.raises(ValueError):
        codec.pack(TELEMETRY, {**v, "action": 256})
    with pytest.raises(ValueError):
        codec.pack(TELEMETRY, {**v, "pwm_l": -40000})
    with pytest.raises(ValueError):
        codec.pack(TELEMETRY, {k: 0 for k in list(v)[1:]})


def _stream(n, rng, seq0=0):
    frames = []
    for i in range(n):
        v = random_values(TELEMETRY, rng)
        v["seq"] = (seq0 + i) & 0xFFFF
        v["flags"] &= ~FLAG_TX_OVERFLOW  # a flagged frame says one before it was skipped: counted dropped
        frames.append(v)
    return frames


def test_stream_any_chunking_with_garbage():
    rng = random.Random(1)
    sent = _stream(300, rng, seq0=65400)  # crosses the wraparound
    wire = bytearray(b"boot: bvq firmware v1\r\n")  # garbage before the first frame
    for i, v in enumerate(sent):
        wire += codec.encode(TELEMETRY, v)
        if i % 37 == 0:
            wire += bytes(rng.randrange(1, 256) for _ in range(rng.randint(1, 60)))  # no 0x00 inside
    d = codec.StreamDecoder()
    got = []
    i = 0
    while i < len(wire):
        k = rng.randint(1, 50)
        got += d.feed(bytes(wire[i : i + k]))
        i += k
    assert [p.values for p in got] == sent
    assert d.stats.crc_errors == 0 and d.stats.dropped == 0
    assert d.stats.malformed > 0  # the garbage was seen and counted, not decoded


def test_sequence_gaps_count_dropped_frames_across_wrap():
    rng = random.Random(2)
    sent = _stream(40, rng, seq0=65520)
    keep = [v for i, v in enumerate(sent) if i not in (5, 6, 7, 20)]  # 4 frames lost; 16 -> 0 wraps
    d = codec.StreamDecoder()
    d.feed(b"".join(codec.encode(TELEMETRY, v) for v in keep))
    assert d.stats.dropped == 4 and d.stats.frames == 36


def test_duplicate_and_restart_are_not_drops():
    rng = random.Random(3)
    a = _stream(10, rng, seq0=500)
    d = codec.StreamDecoder()
    d.feed(b"".join(codec.encode(TELEMETRY, v) for v in a + [a[-1]] + _stream(5, rng, seq0=0)))
    assert d.stats.duplicates == 1 and d.stats.dropped == 0


def test_cut_frame_is_dropped_and_next_frame_survives():
    rng = random.Random(4)
    a, b = _stream(2, rng)
    wa, wb = codec.encode(TELEMETRY, a), codec.encode(TELEMETRY, b)
    d = codec.StreamDecoder()
    got = d.feed(wa[: len(wa) // 2] + wb)  # the first frame is cut before its end delimiter
    assert [p.values for p in got] == [b]
    assert d.stats.malformed == 1 and d.stats.crc_errors == 0  # the cut frame ends at wb's leading 0x00
    d = codec.StreamDecoder()
    got = d.feed(wa[5:-1] + wb[1:])  # a frame missing its start and end runs into the next one
    assert got == [] and d.stats.malformed + d.stats.crc_errors == 1


def test_overlong_chunk_is_bounded():
    d = codec.StreamDecoder()
    d.feed(b"\x01" * 100_000)
    assert len(d._buf) == 0
    d.feed(b"\x00")
    assert d.stats.malformed == 1


def test_every_single_data_byte_error_is_detected():
    """Exhaustive: every value of every non-code byte of 8 frames (the CRC guarantees this)."""
    rng = random.Random(5)
    for _ in range(8):
        w = bytearray(codec.encode(TELEMETRY, random_values(TELEMETRY, rng)))
        stuffed = bytes(w[1:-1])
        codes, i = set(), 0
        while i < len(stuffed):
            codes.add(i + 1)
            i += stuffed[i]
        for pos in range(1, len(w) - 1):
            if pos in codes:
                continue
            orig = w[pos]
            for val in range(256):
                if val == orig:
                    continue
                w[pos] = val
                d = codec.StreamDecoder()
                assert d.feed(bytes(w)) == [], (pos, val)
            w[pos] = orig


def test_code_byte_errors_residual_rate():
    """A corrupted COBS code byte moves zeros: detection is then the CRC's 1 - 2**-16, not certain.
    Measure it: accepted corruptions must stay near 2**-16 of the trials (docs/telemetry.md)."""
    rng = random.Random(6)
    trials = accepted = 0
    for _ in range(2000):
        w = bytearray(codec.encode(TELEMETRY, random_values(TELEMETRY, rng)))
        stuffed, i, codes = bytes(w[1:-1]), 0, []
        while i < len(stuffed):
            codes.append(i + 1)
            i += stuffed[i]
        for pos in codes:
            orig = w[pos]
            for val in range(1, 256):
                if val != orig:
                    w[pos] = val
                    trials += 1
                    accepted += len(codec.StreamDecoder().feed(bytes(w)))
            w[pos] = orig
    assert trials > 300_000
    assert accepted <= 8 * trials / 65536 + 2


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=2000), st.lists(st.integers(1, 64), min_size=1, max_size=40))
def test_fuzz_random_bytes_never_crash(data, cuts):
    d = codec.StreamDecoder()
    i = 0
    for c in cuts * 100:
        if i >= len(data):
            break
        for p in d.feed(data[i : i + c]):
            assert p.message in MESSAGES
        i += c
    d.feed(data[i:])
    s = d.stats
    assert s.bytes == len(data)
    assert len(d._buf) <= fields.MAX_RAW_SIZE + 1


@settings(max_examples=300, deadline=None)
@given(
    values_st(TELEMETRY),
    st.integers(0, 10_000),
    st.integers(1, 2),
    st.integers(1, 255),
    st.binary(max_size=64),
)
def test_fuzz_corrupted_frame_never_accepted(v, where, burst, xor, junk):
    """Any burst of 1-2 bytes xor-ed into the unstuffed frame (<= 16 bits: CRC-guaranteed),
    any truncation, and garbage glued on: the corrupted frame is never accepted, and a good
    frame after it still is."""
    raw = bytearray(codec.pack(TELEMETRY, v))
    pos = where % len(raw)
    for k in range(burst):
        if pos + k < len(raw):
            raw[pos + k] ^= xor if k == 0 else (xor * 7 + 1) & 0xFF
    bad = b"\x00" + cobs.encode(bytes(raw)) + b"\x00"
    good = codec.encode(TELEMETRY, v)
    cut = good[: 1 + where % (len(good) - 2)]
    d = codec.StreamDecoder()
    got = d.feed(junk + bad + cut + good)
    assert [p.values for p in got] == [v]


def test_hil_refuses_a_duty_beyond_the_target_even_without_compare():
    """A stand-in board (tests/twin_board.py), because no firmware here answers out of range: it
    reports 128 x the duties it drives."""
    import pytest
    from twin_board import TwinBoard

    from bvq.errors import BvqError
    from bvq.hil.controller import HilController
    from bvq.pipeline import policy as pf
    from bvq.pipeline.defaults import DEFAULT_POLICY
    from bvq.sim.world import Sensing

    hil = HilController(TwinBoard(pf.load(DEFAULT_POLICY), duty_scale=128), pwm_max=255, reply_timeout_s=0.2)
    hil.reset(None)
    with pytest.raises(BvqError, match="beyond this target's"):
        hil.act(None, Sensing(300, 300, 0, 0, 260, 260, 0.26, 0.26, False))
