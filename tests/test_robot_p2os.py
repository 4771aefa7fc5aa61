"""P2OS codec: the fact sheet's worked packets byte for byte, SIP/CONFIG layouts, odometry unwrap,
and a decoder that survives any input (docs/P2OS.md)."""

from __future__ import annotations

import math
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from difnav_cli.errors import DifnavError
from difnav_cli.robot import p2os


def hx(text: str) -> bytes:
    return bytes.fromhex(text)


# --- worked packets (observed bytes from the fact sheet) ------------------------------------------

WORKED = [
    (p2os.sync0, "FA FB 03 00 00 00"),
    (p2os.sync1, "FA FB 03 01 00 01"),
    (p2os.sync2, "FA FB 03 02 00 02"),
    (p2os.pulse, "FA FB 03 00 00 00"),
    (p2os.open_, "FA FB 03 01 00 01"),
    (p2os.close, "FA FB 03 02 00 02"),
    (lambda: p2os.vel(200), "FA FB 06 0B 3B C8 00 D3 3B"),
    (lambda: p2os.vel(-200), "FA FB 06 0B 1B C8 00 D3 1B"),
    (lambda: p2os.enable(True), "FA FB 06 04 3B 01 00 05 3B"),
    (p2os.stop, "FA FB 03 1D 00 1D"),
    (lambda: p2os.say("ab"), "FA FB 07 0F 2B 02 61 62 11 EE"),
]


@pytest.mark.parametrize("build, expected", WORKED)
def test_worked_packets_byte_for_byte(build, expected):
    assert build() == hx(expected)


AMRISIM_SYNC2 = hx("FA FB 18 02 41 4D 52 49 53 69 6D 00 50 69 6F 6E 65 65 72 00 70 32 64 78 00 EA BD")


def test_sync2_reply_observed_bytes_decode_and_encode():
    (pkt,) = p2os.Decoder().feed(AMRISIM_SYNC2)
    ident = p2os.decode_sync2_reply(pkt)
    assert ident == p2os.RobotId("AMRISim", "Pioneer", "p2dx")
    assert p2os.encode_sync2_reply(ident) == AMRISIM_SYNC2


def test_checksum_by_hand():
    # 0x0F2B + 0x0261 = 0x118C; odd last byte 0x62 XORed: 0x11EE.
    assert p2os.checksum(bytes([0x0F, 0x2B, 0x02, 0x61, 0x62])) == 0x11EE
    # pairs wrap modulo 2^16: 0xFFFF + 0x0002 = 0x0001
    assert p2os.checksum(bytes([0xFF, 0xFF, 0x00, 0x02])) == 0x0001
    assert p2os.checksum(b"") == 0


def test_argument_encoding():
    assert p2os.encode_int_arg(0) == hx("3B 00 00")
    assert p2os.encode_int_arg(-1) == hx("1B 01 00")
    assert p2os.encode_int_arg(0x1234) == hx("3B 34 12")
    assert p2os.encode_str_arg("hi") == hx("2B 02 68 69")
    with pytest.raises(ValueError):
        p2os.encode_int_arg(70000)


def test_rvel_and_vel_round_and_saturate():
    assert p2os.rvel(-10) == p2os.command(p2os.RVEL, -10)
    assert p2os.vel(199.6) == p2os.vel(200)
    assert p2os.vel(1e9) == p2os.command(p2os.VEL, 0x7FFF)


def test_parse_command_inverts_builders():
    dec = p2os.Decoder()
    stream = p2os.vel(-200) + p2os.say("ab") + p2os.stop() + p2os.vel2(-1, 2)
    got = [p2os.parse_command(p) for p in dec.feed(stream)]
    assert got[:3] == [(p2os.VEL, -200), (p2os.SAY, b"ab"), (p2os.STOP, None)]
    cmd, arg = got[3]
    raw = arg & 0xFFFF
    assert cmd == p2os.VEL2 and raw >> 8 == 0xFF and raw & 0xFF == 2


def test_hostbaud_index():
    assert p2os.hostbaud(38400) == p2os.command(p2os.HOSTBAUD, 2)
    with pytest.raises(ValueError):
        p2os.hostbaud(12345)


# --- SIP ------------------------------------------------------------------------------------------

def _hand_sip(sonars: list[tuple[int, int]], declared: int | None = None, tail: bytes = b"") -> bytes:
    """A SIP assembled field by field at the fact sheet's offsets (independent of encode_sip)."""
    body = bytearray([0x33])                           # offset 3
    body += struct.pack("<H", 0x8000 | 0x1234)          # 4-5 XPOS (bit 15 set: must be masked off)
    body += struct.pack("<H", 0x0042)                   # 6-7 YPOS
    body += struct.pack("<h", -1024)                    # 8-9 THPOS
    body += struct.pack("<h", -150)                     # 10-11 L VEL
    body += struct.pack("<h", 250)                      # 12-13 R VEL
    body += bytes([123])                                # 14 BATTERY
    body += struct.pack("<H", 0x0100)                   # 15-16 STALL/BUMP: right wheel stalled
    body += struct.pack("<h", 77)                       # 17-18 CONTROL
    body += struct.pack("<H", 0x0003)                   # 19-20 FLAGS: motors on, sonar array 1
    body += bytes([45])                                 # 21 COMPASS
    body += bytes([len(sonars) if declared is None else declared])   # 22 SONAR COUNT
    for num, rng in sonars:
        body += bytes([num]) + struct.pack("<H", rng)
    body += bytes([1, 2, 3, 4, 5])                      # GRIP ANPORT ANALOG DIGIN DIGOUT
    body += tail
    c = p2os.checksum(bytes(body))
    return b"\xfa\xfb" + bytes([len(body) + 2]) + bytes(body) + bytes([c >> 8, c & 0xFF])


def test_sip_fields_at_fact_sheet_offsets():
    raw = _hand_sip([(3, 1000), (12, 18657)])
    assert raw[4:6] == struct.pack("<H", 0x9234)        # offsets as documented
    (pkt,) = p2os.Decoder().feed(raw)
    s = p2os.decode_sip(pkt)
    assert (s.xpos, s.ypos, s.thpos, s.lvel, s.rvel) == (0x1234, 0x42, -1024, -150, 250)
    assert (s.battery, s.control, s.compass) == (123, 77, 45)
    assert s.right_stalled and not s.left_stalled and s.stalled and s.bumpers == 0
    assert s.motors_enabled and s.sonar_on and s.moving
    assert s.sonars == ((3, 1000), (12, 18657))
    assert (s.grip, s.anport, s.analog, s.digin, s.digout) == (1, 2, 3, 4, 5)
    assert s.tail is None


def test_sip_declaring_more_sonars_than_it_holds_is_rejected():
    # Observed: a SIP right after SONAR 1 declares 16 readings but carries none.
    (pkt,) = p2os.Decoder().feed(_hand_sip([], declared=16))
    with pytest.raises(p2os.ProtocolError, match="16 sonar readings"):
        p2os.decode_sip(pkt)
    (pkt,) = p2os.Decoder().feed(_hand_sip([(0, 5), (1, 6)], declared=3))
    with pytest.raises(p2os.ProtocolError):
        p2os.decode_sip(pkt)


def test_sip_too_short_is_rejected():
    with pytest.raises(p2os.ProtocolError):
        p2os.decode_sip(p2os.Packet(0x32, b"\x00" * 10))
    with pytest.raises(p2os.ProtocolError):
        p2os.decode_sip(p2os.Packet(0x20, b""))


@pytest.mark.parametrize("tail, expected", [
    (b"", None),
    (struct.pack("<H", 129), p2os.SipTail(129, None, None, None)),
    (struct.pack("<HB", 129, 2), p2os.SipTail(129, 2, None, None)),
    (struct.pack("<HBh", 129, 2, -35), p2os.SipTail(129, 2, -35, None)),
    (struct.pack("<HBhH", 129, 2, -35, 0x0F0F) + b"\x99", p2os.SipTail(129, 2, -35, 0x0F0F)),
    (b"\x07", p2os.SipTail(None, None, None, None)),
])
def test_sip_newer_tail_decodes_only_what_is_present(tail, expected):
    (pkt,) = p2os.Decoder().feed(_hand_sip([(0, 1)], tail=tail))
    assert p2os.decode_sip(pkt).tail == expected


sips = st.builds(
    p2os.Sip,
    type=st.sampled_from(p2os.SIP_TYPES),
    xpos=st.integers(0, 0x7FFF), ypos=st.integers(0, 0x7FFF), thpos=st.integers(-2048, 2047),
    lvel=st.integers(-32768, 32767), rvel=st.integers(-32768, 32767), battery=st.integers(0, 255),
    stall_bump=st.integers(0, 0xFFFF), control=st.integers(-32768, 32767), flags=st.integers(0, 0xFFFF),
    compass=st.integers(0, 255),
    sonars=st.lists(st.tuples(st.integers(0, 31), st.integers(0, 0xFFFF)), max_size=32).map(tuple),
    grip=st.integers(0, 255), anport=st.integers(0, 255), analog=st.integers(0, 255),
    digin=st.integers(0, 255), digout=st.integers(0, 255),
    tail=st.one_of(st.none(), st.builds(p2os.SipTail, st.integers(0, 0xFFFF), st.integers(0, 255),
                                        st.integers(-32768, 32767), st.integers(0, 0xFFFF))),
)


@settings(max_examples=80, deadline=None)
@given(sips)
def test_sip_encode_decode_round_trip(sip):
    raw = p2os.encode_sip(sip)
    assert len(raw) <= p2os.MAX_PACKET
    (pkt,) = p2os.Decoder().feed(raw)
    assert p2os.decode_sip(pkt) == sip


def test_sip_encoder_matches_hand_assembly():
    s = p2os.Sip(0x33, 0x1234, 0x42, -1024, -150, 250, 123, 0x0100, 77, 0x0003, 45,
                 ((3, 1000), (12, 18657)), 1, 2, 3, 4, 5)
    hand = bytearray(_hand_sip([(3, 1000), (12, 18657)]))
    hand[5] &= 0x7F  # the encoder writes 15 bits; fix the checksum of the hand version accordingly
    body = bytes(hand[3:-2])
    c = p2os.checksum(body)
    assert p2os.encode_sip(s) == bytes(hand[:-2]) + bytes([c >> 8, c & 0xFF])


# --- CONFIG ---------------------------------------------------------------------------------------

def _config(**extra):
    return p2os.RobotConfig("Pioneer", "p2dx", "S1", "bob", 300, 1200, 300, 1000, 1000, 100, 0, 0, 0, 1, 1,
                            110, 16384, 2000, extra=extra)


def test_config_round_trip_and_truncation():
    cfg = _config(normal_mpacs=0, stall_val=255, stall_count=10)
    (pkt,) = p2os.Decoder().feed(p2os.encode_config(cfg))
    got = p2os.decode_config(pkt)
    assert got == cfg and got.watchdog == 2000 and got.sip_cycle == 100
    # Hand check of the first string fields' layout: class\0 subclass\0 serial\0 4MOTS
    assert pkt.data.startswith(b"Pioneer\0p2dx\0S1\0\x00")
    short = p2os.Packet(p2os.CONFIG_PACKET, pkt.data[: pkt.data.index(b"bob\0") + 4 + 5])
    with pytest.raises(p2os.ProtocolError, match="watchdog|before"):
        p2os.decode_config(short)


# --- odometry -------------------------------------------------------------------------------------

def test_unwrap_forward_across_15_bit_boundary():
    u = p2os.OdometryUnwrap(dist_conv=1.0)
    assert u.update(0x7FF0, 0, 0)[0] == -16          # starts just behind the origin
    assert u.update(0x0010, 0, 0)[0] == 16           # +32 units across the wrap
    assert u.update(0x0FFF, 0, 0)[0] == 0x0FFF


def test_unwrap_backward_across_15_bit_boundary():
    u = p2os.OdometryUnwrap(dist_conv=0.84)
    u.update(0, 5, 0)
    _, y, _ = u.update(0, 0x7FFB, 0)                 # 5 -> -5: delta -10 units
    assert y == pytest.approx(-5 * 0.84)
    x, _, _ = u.update(0x7000, 0x7FFB, 0)            # 0 -> 0x7000 is -4096 units (backwards)
    assert x == pytest.approx(-4096 * 0.84)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(-0x0FFF, 0x0FFF), min_size=1, max_size=200), st.integers(-0x3FFF, 0x3FFF))
def test_unwrap_recovers_any_path_with_small_steps(steps, start):
    u = p2os.OdometryUnwrap(dist_conv=0.5)
    true = start
    u.update(true & 0x7FFF, (-true) & 0x7FFF, 0)
    for d in steps:
        true += d
        x, y, _ = u.update(true & 0x7FFF, (-true) & 0x7FFF, 0)
    assert x == pytest.approx(0.5 * true) and y == pytest.approx(-0.5 * true)


def test_heading_units():
    u = p2os.OdometryUnwrap(dist_conv=1.0)
    assert u.update(0, 0, 1024)[2] == pytest.approx(math.pi / 2)
    assert u.update(0, 0, -1024)[2] == pytest.approx(-math.pi / 2)
    assert abs(u.update(0, 0, 2048)[2]) == pytest.approx(math.pi)
    assert u.update(0, 0, 4096 + 512)[2] == pytest.approx(math.pi / 4)


# --- factors --------------------------------------------------------------------------------------

def test_factors_by_subclass():
    f = p2os.factors_for("P2DX")
    assert (f.dist_conv, f.range_conv, f.diff_conv) == (0.84, 0.268, 0.0056)
    assert f.angle_conv == pytest.approx(0.001534, abs=1e-6)
    assert p2os.factors_for("p3dx").range_conv == 1.0
    with pytest.raises(DifnavError, match="unknown robot subclass 'wheelie'"):
        p2os.factors_for("wheelie")
    own = p2os.ConversionFactors(1.0, 0.001, 1.0, 1.0, 0.005)
    assert p2os.factors_for("wheelie", own) is own


# --- streaming decoder ----------------------------------------------------------------------------

def test_decoder_reassembles_byte_by_byte():
    stream = p2os.vel(200) + p2os.say("ab") + AMRISIM_SYNC2
    d = p2os.Decoder()
    got = []
    for b in stream:
        got += d.feed(bytes([b]))
    assert [p.body for p in got] == [p2os.vel(200)[3:-2], p2os.say("ab")[3:-2], AMRISIM_SYNC2[3:-2]]
    assert d.stats.garbage_bytes == 0 and d.stats.packets == 3


def test_decoder_skips_and_counts_garbage_and_bad_checksums():
    good = p2os.vel(200)
    bad = bytearray(p2os.enable(True))
    bad[-1] ^= 0x01
    d = p2os.Decoder()
    got = d.feed(b"\x00\x11\xfa" + bytes(bad) + good)
    assert [p.body for p in got] == [good[3:-2]]
    assert d.stats.bad_checksums == 1
    assert d.stats.garbage_bytes == 3 + len(bad)


def test_decoder_finds_packet_hidden_behind_bogus_header():
    # A stray header with a large count swallows the real packet until the checksum fails.
    d = p2os.Decoder()
    got = d.feed(b"\xfa\xfb\x20" + p2os.stop() + b"\x00" * 40)
    assert [p.type for p in got] == [p2os.STOP]


@settings(max_examples=150, deadline=None)
@given(st.lists(st.binary(max_size=64), max_size=12))
def test_decoder_never_raises_and_accounts_for_every_byte(chunks):
    d = p2os.Decoder()
    total = in_packets = 0
    for c in chunks:
        total += len(c)
        for p in d.feed(c):
            in_packets += len(p.data) + 6
            if p.type in p2os.SIP_TYPES:
                try:
                    p2os.decode_sip(p)
                except p2os.ProtocolError:
                    pass
    s = d.stats
    assert s.garbage_bytes + in_packets + d.pending == total


@settings(max_examples=150, deadline=None)
@given(sips, st.lists(st.tuples(st.integers(0, 10_000), st.integers(0, 255)), min_size=1, max_size=4),
       st.integers(1, 40))
def test_mutated_sips_never_raise_and_good_neighbour_survives(sip, mutations, split):
    raw = bytearray(p2os.encode_sip(sip))
    for pos, val in mutations:
        raw[pos % len(raw)] = val
    trailer = p2os.stop()
    stream = bytes(raw) + trailer
    d = p2os.Decoder()
    got = d.feed(stream[:split]) + d.feed(stream[split:])
    for p in got:
        if p.type in p2os.SIP_TYPES:
            try:
                p2os.decode_sip(p)
            except p2os.ProtocolError:
                pass
    # The mutated packet may swallow bytes, but a pending bogus header must not hide STOP for long:
    got += d.feed(b"\x00" * 200)
    assert any(p.type == p2os.STOP and p.data == b"" for p in got)
