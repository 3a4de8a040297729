"""Property-based fuzzing of the pure pipeline (hypothesis).

- random bytes in random chunks: nothing escapes, and every candidate is accounted for
  (good + rejected == frames);
- mutated valid sentences: nothing escapes, and a one-character substitution inside a
  sentence's payload is always caught (bad checksum), never decoded as data;
- valid sentences buried in garbage (any bytes before each sentence, the sentence, a
  line end): every one of them is still decoded, whatever the chunking.
"""

from __future__ import annotations

from pathlib import Path

import morvarid_drivers.compass as compass
import morvarid_drivers.gnss as gnss
import morvarid_drivers.imu as imu
import morvarid_drivers.sonar as sonar
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from morvarid_drivers.core import DriverCore
from morvarid_drivers.framing import LineAssembler, split_checksum
from morvarid_drivers.nmea import Reject, Rejected, SentenceDecoder

DATA = Path(__file__).parent / "data"
FUZZ = settings(
    deadline=None, max_examples=150, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)

DEVICES = {
    "gnss": (gnss.GnssConfig(), gnss.GnssMapper, gnss.SUPPORTED, "gnss_receiver.log"),
    "compass": (compass.CompassConfig(), compass.CompassMapper, compass.SUPPORTED, None),
    "imu": (imu.ImuConfig(), imu.ImuMapper, imu.SUPPORTED, "imu_vn100.log"),
    "sonar": (sonar.SonarConfig(), None, sonar.SUPPORTED, "sonar_center.log"),
}


def make_core(device):
    cfg, mapper_cls, supported, _ = DEVICES[device]
    mapper = sonar.SonarMapper(cfg, "center", 0.3) if device == "sonar" else mapper_cls(cfg)
    return DriverCore(mapper, supported, cfg)


def valid_sentences() -> list[str]:
    """Every sentence of the golden captures that decodes with a checksum."""
    out = []
    dec = SentenceDecoder(
        set(gnss.SUPPORTED) | set(compass.SUPPORTED) | set(imu.SUPPORTED) | set(sonar.SUPPORTED)
    )
    for name in ("gnss_receiver.log", "compass_fluxgate.log", "imu_vn100.log", "sonar_center.log"):
        for f in LineAssembler(128).feed((DATA / name).read_bytes()):
            if f.reject is None and split_checksum(f.text).status == "ok":
                try:
                    dec.decode(f.text)
                except Rejected:
                    continue
                out.append(f.text)
    return sorted(set(out))


VALID = valid_sentences()
ALL_DECODER = SentenceDecoder(
    set(gnss.SUPPORTED) | set(compass.SUPPORTED) | set(imu.SUPPORTED) | set(sonar.SUPPORTED)
)


def feed_chunks(core, data: bytes, cuts: list[int]):
    frames, outs = [], []
    pos = 0
    for c in sorted(set(c % (len(data) + 1) for c in cuts)) + [len(data)]:
        if c > pos:
            f, o = core.feed(data[pos:c], 1.0)
            frames += f
            outs += o
            pos = c
    return frames, outs


def test_pool_is_large_and_varied():
    kinds = {ALL_DECODER.decode(s).kind for s in VALID}
    assert len(VALID) > 100
    assert {"GGA", "RMC", "VTG", "GST", "ZDA", "HDT", "HDG", "ROT", "VNYMR", "DBT", "DPT"} <= kinds


# bytes that look like NMEA often enough to reach the decoder and the mappers
NMEA_ISH = st.lists(
    st.sampled_from(list(b"$!*,.\r\n\x00\\0123456789ABCDEFGHNPTVWXYZ-+") + [0x80, 0xB5, 0xFF]),
    max_size=3000,
).map(bytes)
WORDS = st.lists(
    st.sampled_from(
        ["$GPGGA,", "$HCHDT,", "$VNYMR,", "$SDDPT,", "$GPRMC,", "*", ",", "\r\n", "1", "A", "N"]
    ),
    max_size=300,
).map(lambda w: "".join(w).encode())


@FUZZ
@given(
    device=st.sampled_from(sorted(DEVICES)),
    data=st.one_of(st.binary(max_size=3000), NMEA_ISH, WORDS),
    cuts=st.lists(st.integers(0, 3000), max_size=20),
)
def test_random_bytes_never_raise_and_are_accounted(device, data, cuts):
    core = make_core(device)
    frames, _ = feed_chunks(core, data, cuts)
    s = core.stats
    assert len(frames) == s.good_total + s.rejected_total
    assert core.assembler.bytes == len(data)
    assert len(core.assembler._pending) <= core.assembler.max_length


# printable ASCII except the NMEA delimiters and checksum separator
SAFE = [chr(c) for c in range(0x20, 0x7F) if chr(c) not in "$!*\\"]


@FUZZ
@given(
    sentence=st.sampled_from(VALID),
    where=st.integers(min_value=0),
    char=st.sampled_from(SAFE),
)
def test_single_substitution_in_payload_is_always_caught(sentence, where, char):
    star = sentence.rfind("*")
    i = 1 + where % (star - 1)  # a payload position: between '$' and '*'
    if sentence[i] == char:
        return
    mutated = sentence[:i] + char + sentence[i + 1 :]
    try:
        ALL_DECODER.decode(mutated)
    except Rejected as exc:
        assert exc.reason is Reject.BAD_CHECKSUM  # one changed byte always changes the XOR
    else:
        raise AssertionError(f"mutated sentence decoded: {mutated!r}")


MUTATIONS = st.lists(
    st.tuples(
        st.sampled_from(["replace", "delete", "insert", "dup"]),
        st.integers(0),
        st.binary(min_size=1, max_size=3),
    ),
    min_size=1,
    max_size=4,
)


@FUZZ
@given(
    device=st.sampled_from(sorted(DEVICES)),
    sentences=st.lists(st.sampled_from(VALID), min_size=1, max_size=8),
    mutations=MUTATIONS,
    cuts=st.lists(st.integers(0, 2000), max_size=10),
)
def test_mutated_streams_never_raise(device, sentences, mutations, cuts):
    data = bytearray("".join(s + "\r\n" for s in sentences).encode())
    for op, pos, blob in mutations:
        p = pos % (len(data) + 1)
        if op == "replace" and p < len(data):
            data[p] = blob[0]
        elif op == "delete" and p < len(data):
            del data[p : p + len(blob)]
        elif op == "insert":
            data[p:p] = blob
        elif op == "dup":
            data[p:p] = data[p : p + 40]
    core = make_core(device)
    frames, _ = feed_chunks(core, bytes(data), cuts)
    assert len(frames) == core.stats.good_total + core.stats.rejected_total


@FUZZ
@given(
    items=st.lists(
        st.tuples(
            st.binary(max_size=200),
            st.sampled_from(VALID),
            st.sampled_from(["\r\n", "\n", "\r", "\x00"]),
        ),
        min_size=1,
        max_size=10,
    ),
    tail=st.binary(max_size=200),
    cuts=st.lists(st.integers(0, 4000), max_size=25),
)
def test_valid_sentences_buried_in_garbage_are_all_decoded(items, tail, cuts):
    data = b"".join(g + s.encode() + eol.encode() for g, s, eol in items) + tail
    a = LineAssembler(128)
    frames = []
    pos = 0
    for c in sorted(set(c % (len(data) + 1) for c in cuts)) + [len(data)]:
        if c > pos:
            frames += a.feed(data[pos:c])
            pos = c
    decoded = []
    for f in frames:
        if f.reject is None:
            try:
                ALL_DECODER.decode(f.text)
            except Rejected:
                continue
            decoded.append(f.text)
    want = [s for _, s, _ in items]
    it = iter(decoded)
    assert all(any(d == w for d in it) for w in want), (want, decoded)  # in order


FIELD_TEXT = st.one_of(
    st.just(""),
    st.from_regex(r"[-+]?[0-9]{0,6}(\.[0-9]{0,6})?", fullmatch=True),
    st.text(alphabet="0123456789.-+ENSWTAVMCfFKXx ", max_size=12),
)


@FUZZ
@given(
    sentence=st.sampled_from(VALID),
    edits=st.lists(st.tuples(st.integers(0), FIELD_TEXT), min_size=1, max_size=5),
)
def test_fields_rewritten_with_a_valid_checksum_never_raise(sentence, edits):
    """Garbage *inside* well-framed sentences reaches the mappers: they must reject it
    (counted) or return sane values, never raise."""
    from morvarid_drivers.framing import with_checksum

    payload = sentence[1 : sentence.rfind("*")]
    fields = payload.split(",")
    for pos, text in edits:
        fields[1 + pos % (len(fields) - 1)] = text
    mutated = with_checksum(",".join(fields))
    kind = ALL_DECODER.decode(sentence).kind
    device = next(d for d, (_, _, sup, _) in DEVICES.items() if kind in sup or kind[-3:] in sup)
    core = make_core(device)
    frames, outs = core.feed((mutated + "\r\n").encode(), 1.0)
    assert len(frames) == core.stats.good_total + core.stats.rejected_total == 1
    for o in outs:
        if isinstance(o, gnss.GnssFix):
            assert o.latitude is None or -90.0 <= o.latitude <= 90.0
            assert o.longitude is None or -180.0 <= o.longitude <= 180.0
            if o.has_data:
                assert o.latitude is not None and o.longitude is not None
            assert all(c == c and abs(c) < float("inf") for c in o.covariance)
        if isinstance(o, compass.Heading):
            assert -3.1416 <= o.yaw < 3.1416
        if isinstance(o, imu.ImuSample) and o.orientation is not None:
            assert abs(sum(c * c for c in o.orientation) - 1.0) < 1e-9
        if isinstance(o, sonar.Depth):
            assert o.below_transducer >= 0.0
