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
from morvarid_ingest import cdr, ingest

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
