"""Property tests of the ingest (hypothesis): nothing a log holds makes it raise, and a
shuffled log laced with garbage keeps every valid sentence exactly once."""

import tempfile
from collections import Counter
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from morvarid_common import contract
from morvarid_common.framing import with_checksum

from morvarid_bag import bag as bagmod
from morvarid_ingest import cdr, ingest, scan

RAW = (contract.GNSS_NMEA, contract.COMPASS_NMEA, contract.IMU_RAW, contract.SONAR_NMEA,
       contract.FIELD_NMEA)  # fmt: skip


def ingest_bytes(data: bytes, name: str = "in.log") -> tuple[dict, Path]:
    d = Path(tempfile.mkdtemp(prefix="ingest-prop-"))
    (d / name).write_bytes(data)
    ing = ingest.Ingest(d / "bag")
    ing.add_file(d / name)
    return ing.close(), d / "bag"


def kept_texts(bag) -> Counter:
    out = Counter()
    with bagmod.BagReader(bag) as r:
        topics = [r.find(t) for t in RAW if r.find(t)]
        for _, _, raw in r.messages(topics):
            text = cdr.string_from_cdr(raw)
            if text.startswith("\\"):  # the sonar's TAG block
                text = text[text.index("\\", 1) + 1 :]
            out[text] += 1
    return out


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.binary(max_size=3000))
def test_any_bytes_no_exception(data):
    summary, _ = ingest_bytes(data)
    assert summary["lines"] >= 0


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.binary(max_size=2000))
def test_any_bytes_gzip_no_exception(data):
    import gzip

    summary, _ = ingest_bytes(gzip.compress(data), "in.log.gz")
    assert summary["inputs"][0]["gzip"]


def _sentence(kind: int, i: int) -> str:
    s = i % 60
    tod = f"12{(i // 60) % 60:02d}{s:02d}.{i % 100:02d}"
    return [
        with_checksum(f"GPGGA,{tod},3651.{i:05d},N,05322.14000,E,1,10,0.9,-27.4,M,-18.2,M,,"),
        with_checksum(f"GNRMC,{tod},A,3651.{i:05d},N,05322.1,E,2.0,90.0,150618,,,A"),
        with_checksum(f"HEHDT,{i % 360}.{i % 10},T"),
        with_checksum(f"SDDPT,{i % 90}.{i % 10},0.5"),
        with_checksum(f"WIMWV,{i % 360}.0,R,{i % 30}.{i % 10},N,A"),
        with_checksum(f"AIVDM,1,1,,A,13aG{i:06d}PHid,0", "!"),
        with_checksum(f"PXYZA,{i},proprietary"),
    ][kind]


garbage = st.binary(max_size=60).map(lambda b: b.replace(b"\r", b"").replace(b"\n", b""))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(st.integers(0, 6), min_size=1, max_size=80),
    st.randoms(use_true_random=False),
    st.lists(garbage, max_size=30),
    st.lists(st.sampled_from([b"\r\n", b"\n", b"\r"]), min_size=1, max_size=5),
)
def test_every_valid_sentence_kept_exactly_once(kinds, rnd, junk, ends):
    sentences = [_sentence(k, i) for i, k in enumerate(kinds)]
    lines = [s.encode() for s in sentences] + list(junk)
    rnd.shuffle(lines)
    data = b"".join(line + ends[i % len(ends)] for i, line in enumerate(lines))
    summary, bag = ingest_bytes(data)
    kept = kept_texts(bag)
    assert all(kept[s] == 1 for s in sentences)


def _bag_messages(bag) -> list:
    with bagmod.BagReader(bag) as r:
        return [(t, n, bytes(raw)) for t, n, raw in r.messages()]


_variant = st.sampled_from(["ok", "lower_hex", "bad_checksum", "no_checksum", "prefix",
                            "glued", "cut", "ctrl", "tag", "space"])  # fmt: skip


def _variant_line(s: str, v: str, i: int) -> bytes:
    if v == "lower_hex":
        return (s[:-2] + s[-2:].lower()).encode()
    if v == "bad_checksum":
        return (s[:-2] + ("00" if s[-2:] != "00" else "11")).encode()
    if v == "no_checksum":
        return s[:-3].encode()
    if v == "prefix":
        return f"12:00:{i % 60:02d}.5 {s}".encode()
    if v == "glued":
        return (s + s).encode()
    if v == "cut":
        return s[: max(2, len(s) // 2)].encode()
    if v == "ctrl":
        return (s[:5] + "\x07" + s[5:]).encode()
    if v == "tag":
        return ("\\c:1529064000*00\\" + s).encode()
    if v == "space":
        return (s + " ").encode()
    return s.encode()


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.integers(0, 6), _variant), min_size=1, max_size=60),
       st.lists(garbage, max_size=10))  # fmt: skip
def test_the_fast_path_changes_nothing(items, junk):
    """Lines the block scan (scan.plain_lines) sends straight on give the same bag and
    summary, message for message, as the one-line-at-a-time path for every line."""
    lines = [_variant_line(_sentence(k, i), v, i) for i, (k, v) in enumerate(items)] + junk
    data = b"\r\n".join(lines) + b"\n"
    fast_summary, fast_bag = ingest_bytes(data)
    real = scan.plain_lines
    try:
        scan.plain_lines = lambda block: [-1] * len(block)
        slow_summary, slow_bag = ingest_bytes(data)
    finally:
        scan.plain_lines = real
    for s in (fast_summary, slow_summary):
        s.pop("inputs")
    assert fast_summary == slow_summary
    assert _bag_messages(fast_bag) == _bag_messages(slow_bag)


def test_a_cut_or_multi_member_gzip_keeps_what_it_holds():
    import gzip

    block = "".join(_sentence(2, i) + "\r\n" for i in range(2000)).encode()
    summary, bag = ingest_bytes(gzip.compress(block) + gzip.compress(block), "two.log.gz")
    assert summary["devices"]["compass"]["sentences"] == 4000  # `cat a.gz b.gz`
    assert "bad_gzip" not in summary["quirks"]
    whole = gzip.compress(block)
    summary, bag = ingest_bytes(whole[: len(whole) // 2], "cut.log.gz")  # logger killed
    assert 100 < summary["devices"]["compass"]["sentences"] < 2000  # the part before the cut
    assert summary["quirks"]["bad_gzip"] == 1 and "cut short" in summary["inputs"][0]["gzip_error"]


def test_a_long_log_without_any_time_starts_at_1_s_and_goes_forward():
    data = "".join(_sentence(2, i) + "\n" for i in range(25000)).encode()  # > max_pending
    summary, bag = ingest_bytes(data)
    assert summary["quirks"]["no_time"] == 1
    with bagmod.BagReader(bag) as r:
        times = [t for _, t, _ in r.messages([r.find(contract.COMPASS_NMEA)])]
    assert len(times) == 25000 and times[0] == 1_000_000_000
    assert all(b > a for a, b in zip(times, times[1:], strict=False))
