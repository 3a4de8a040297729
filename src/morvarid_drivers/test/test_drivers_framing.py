"""LineAssembler and checksum: every framing fault of the issue, in isolation."""

from __future__ import annotations

import random

import pytest
from morvarid_drivers.framing import (
    LineAssembler,
    nmea_checksum,
    split_checksum,
    tag_block,
    with_checksum,
)

GGA = with_checksum("GPGGA,123519.00,4807.03800,N,01131.00000,E,1,08,0.9,545.4,M,46.9,M,,")
RMC = with_checksum("GPRMC,123519.00,A,4807.03800,N,01131.00000,E,0.50,84.4,230394,3.1,W,A")


def texts(frames):
    return [f.text for f in frames]


def test_known_checksum():
    # the textbook GGA of the NMEA references
    body = "GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"
    assert nmea_checksum(body) == 0x47
    assert with_checksum(body).endswith("*47")


@pytest.mark.parametrize("eol", [b"\r\n", b"\n", b"\r", b"\n\r", b"\r\r\n"])
def test_line_endings(eol):
    a = LineAssembler()
    data = GGA.encode() + eol + RMC.encode() + eol
    assert texts(a.feed(data)) == [GGA, RMC]
    assert a.junk_bytes == 0


def test_partial_reads_byte_by_byte():
    a = LineAssembler()
    data = (GGA + "\r\n" + RMC + "\r\n").encode()
    out = []
    for i in range(len(data)):
        out += a.feed(data[i : i + 1])
    assert texts(out) == [GGA, RMC]


def test_unterminated_sentence_waits_for_its_line_end():
    a = LineAssembler()
    assert a.feed(GGA.encode()) == []
    assert texts(a.feed(b"\r\n")) == [GGA]


def test_junk_before_start_is_dropped_and_counted():
    a = LineAssembler()
    junk = bytes([0xB5, 0x62, 0x01, 0x07, 0xFF, 0x80])
    assert texts(a.feed(junk + GGA.encode() + b"\r\n")) == [GGA]
    assert a.junk_bytes == len(junk)


def test_double_dollar():
    a = LineAssembler()
    assert texts(a.feed(b"$" + GGA.encode() + b"\r\n")) == [GGA]
    assert a.junk_bytes == 1


def test_two_sentences_glued_on_one_line():
    a = LineAssembler()
    assert texts(a.feed((GGA + RMC + "\r\n").encode())) == [GGA, RMC]


def test_nul_padding_between_and_around_sentences():
    a = LineAssembler()
    data = b"\x00" * 5 + GGA.encode() + b"\x00" * 7 + b"\r\n" + RMC.encode() + b"\x00\x00"
    assert texts(a.feed(data)) == [GGA, RMC]


def test_nul_inside_a_sentence_splits_it():
    a = LineAssembler()
    data = (GGA[:20] + "\x00" + GGA[20:] + "\r\n").encode()
    out = a.feed(data)
    assert len(out) == 1 and out[0].text == GGA[:20]  # the fragment; its tail is junk
    assert split_checksum(out[0].text).status == "missing"


def test_too_long_terminated_line_is_flagged():
    a = LineAssembler(max_length=80)
    long = with_checksum("GPGGA," + "1" * 90)
    out = a.feed((long + "\r\n" + GGA + "\r\n").encode())
    assert [(f.text, f.reject) for f in out] == [(long, "too_long"), (GGA, None)]


def test_configurable_max_length_accepts_vnymr():
    vn = with_checksum("VNYMR," + ",".join(["+010.000"] * 3 + ["+0.2659"] * 3 + ["-9.797"] * 6))
    assert 80 < len(vn) <= 128
    assert LineAssembler(80).feed((vn + "\r\n").encode())[0].reject == "too_long"
    assert LineAssembler(128).feed((vn + "\r\n").encode())[0].reject is None


def test_unterminated_over_long_line_is_cut_once_and_memory_stays_bounded():
    a = LineAssembler(max_length=80)
    out = a.feed(b"$GPGGA," + b"9" * 500)
    assert [f.reject for f in out] == ["too_long"]
    for _ in range(100):  # the same line goes on and on
        assert a.feed(b"9" * 1000) == []
    assert len(a._pending) <= 80
    assert texts(a.feed(b"\r\n" + GGA.encode() + b"\r\n")) == [GGA]


def test_unterminated_binary_is_junk_and_bounded():
    a = LineAssembler(max_length=80)
    blob = bytes(range(0x80, 0x100)) * 8  # no terminator, no start delimiter
    assert a.feed(blob) == []
    assert len(a._pending) <= 80
    assert a.junk_bytes >= len(blob) - 80
    assert texts(a.feed(GGA.encode() + b"\r\n")) == [GGA]


def test_glued_sentences_split_even_without_line_end_when_the_tail_grows():
    a = LineAssembler(max_length=80)
    out = a.feed((GGA + RMC).encode())  # no terminator yet; GGA is complete
    assert texts(out) == [GGA]
    assert texts(a.feed(b"\r\n")) == [RMC]


def test_tag_block_is_kept():
    a = LineAssembler()
    tb = tag_block("port")
    out = a.feed((tb + GGA + "\r\n").encode())
    assert out[0].text == GGA and out[0].tag.startswith("s:port*")
    assert a.junk_bytes == 0


def test_exclamation_start_delimiter():
    a = LineAssembler()
    ais = "!AIVDM,1,1,,A,13aEOK?P00PD2wVMdLDRhgvL289?,0*26"
    assert texts(a.feed((ais + "\r\n" + GGA + "\r\n").encode())) == [ais, GGA]


def test_reset_drops_partial_line():
    a = LineAssembler()
    a.feed(GGA[:30].encode())
    a.reset()
    assert texts(a.feed(GGA[30:].encode() + b"\r\n" + RMC.encode() + b"\r\n")) == [RMC]


@pytest.mark.parametrize("seed", range(5))
def test_frames_do_not_depend_on_chunking(seed):
    rng = random.Random(seed)
    parts = [GGA, "\x00\x00", "$" + RMC, GGA + RMC, "\xb5\x62\x01", GGA.lower()[:-2] + "47"]
    data = "\r\n".join(parts).encode("latin-1") + b"\r\n"
    whole = LineAssembler().feed(data)
    a = LineAssembler()
    got = []
    i = 0
    while i < len(data):
        n = rng.randint(1, 40)
        got += a.feed(data[i : i + n])
        i += n
    assert got == whole
    assert len(whole) == 5


@pytest.mark.parametrize(
    "text,status",
    [
        (GGA, "ok"),
        (GGA[:-2] + GGA[-2:].lower(), "ok"),
        (GGA[: GGA.rfind("*")], "missing"),
        (GGA[: GGA.rfind("*")] + "*XX", "missing"),
        (GGA[:-1] + ("0" if GGA[-1] != "0" else "1"), "bad"),
        (GGA + "5", "malformed"),
        (GGA[:-2] + "G1", "malformed"),
        (GGA + " ", "ok"),
    ],
)
def test_split_checksum(text, status):
    assert split_checksum(text).status == status


def test_tag_block_reads_back_what_it_writes():
    from morvarid_common.framing import split_tag_block

    sentence = "$SDDBT,19.7,f,6.0,M,3.3,F*05"
    tag = split_tag_block(tag_block("stbd") + sentence)
    assert tag.source == "stbd" and tag.sentence == sentence
    both = split_tag_block(f"\\s:port,c:1700000000*{nmea_checksum('s:port,c:1700000000'):02X}\\x")
    assert both.fields == {"s": "port", "c": "1700000000"} and both.sentence == "x"
    assert split_tag_block(sentence) is None  # no block
    assert split_tag_block(r"\s:port*00\$SDDBT") is None  # wrong checksum
    assert split_tag_block(r"\s:port*4") is None  # unterminated
    assert split_tag_block("\\s:port\\$SDDBT") is None  # no checksum
