"""The ingest's fast parsed path (fastparse) against the reference path (the drivers'
SentenceDecoder with pynmea2, their mappers, ros_convert's ROS messages, cdr.ros_to_cdr):
the same bag, message for message and byte for byte, and the same summary, on a varied
made-up log (every sentence type the drivers read, empty fields, garbage values,
malformed and lower-case checksums, lines over 82 characters, several talkers, repeated
and backward times, TAG blocks, unsupported and proprietary sentences), on shuffles of
it, and on the real logs of data/field."""

import random
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from morvarid_common.framing import tag_block, with_checksum

from morvarid_bag import bag as bagmod
from morvarid_ingest import ingest

FIELD = Path(__file__).parent / "data" / "field"


def _line(i: int, kind: int) -> str:
    """A made-up sentence (SIMULATED values) of one of the varied shapes."""
    s = i % 60
    tod = f"12{(i // 60) % 60:02d}{s:02d}.{(i * 7) % 100:02d}"
    lat = f"3651.{(i * 37) % 100000:05d}"
    talker = ("GP", "GN", "GL", "IN", "gp")[i % 5]
    shapes = [
        f"{talker}GGA,{tod},{lat},N,05322.14000,E,{i % 10},{i % 13},0.{i % 10},-27.4,M,-18.2,M,,",
        f"GPGGA,{tod},{lat},S,05322.1400000000,W,4,24,0.6,12.3456789,M,-18.2345678,M,1.0,0000",
        f"GPGGA,{tod},,,,,0,00,,,M,,M,,",
        f"GPGGA,{tod},{lat},N,05322.14,E,1,10,-0.9,1.0,M,,M,,",  # negative HDOP
        f"GPGGA,{tod},36x1.0,N,05322.14,E,1,10,0.9,1.0,M,,M,,",  # garbage latitude
        f"{talker}RMC,{tod},{'AV'[i % 2]},{lat},N,05322.14000,E,{i % 9}.{i % 10},{i % 360}.0,"
        f"{1 + i % 28:02d}0618,,,{'ADN'[i % 3]}",
        f"GPRMC,{tod},A,{lat},N,05322.14,E,,,,,,A",
        f"GPRMC,{tod},A,,,,,0.0,,150618,,,A",
        f"GPVTG,{i % 360}.0,T,,M,{i % 9}.{i % 10},N,{i % 17}.0,K,{'ADN'[i % 3]}",
        f"GPVTG,{i % 360}.0,{i % 350}.0,{i % 9}.0,{i % 17}.0",  # pre-2.3 layout
        "GPVTG,,T,,M,2.0,N,,K,A",
        "GPGSA,A,3,02,05,12,15,18,24,25,29,,,,,1.5,0.9,1.3",
        "GPGSA,A,1,,,,,,,,,,,,,,,",
        f"GPGST,{tod},1.0,{i % 5}.5,0.8,{i % 90}.0,0.9,1.1,2.0",
        f"GPZDA,{tod},15,06,2018,00,00",
        f"GPGLL,{lat},N,05322.14,E,{tod},{'AV'[i % 2]},A",
        "GPGSV,3,1,12,01,40,083,46,02,17,308,41,12,07,344,39,14,22,228,45",
        f"HEHDT,{i % 360}.{i % 10},T",
        f"HEHDT,{i % 400}.5,T",  # out of range above 360
        "HEHDT,,T",
        f"HCHDG,{i % 360}.0,{i % 3}.0,{'EW'[i % 2]},{i % 5}.0,{'EW'[i % 3 % 2]}",
        f"HCHDG,{i % 360}.0,,,,",
        f"HCHDM,{i % 360}.0,M",
        f"TIROT,{(i % 21) - 10}.0,{'AV'[i % 2]}",
        f"SDDPT,{i % 30}.{i % 10},0.5",
        f"SDDPT,{i % 30}.{i % 10},0.5,100.0",
        "SDDPT,,0.5",
        f"SDDBT,{i % 90}.0,f,{i % 30}.{i % 10},M,{i % 15}.0,F",
        f"SDDBT,{i % 90}.0,f,,M,,F",
        f"YXMTW,{i % 30}.{i % 10},C",
        f"YXMTW,{50 + i % 60}.0,F",
        f"YXMTW,{i % 30}.0,K",
        f"VNYMR,{i % 360 - 180}.0,{i % 20}.0,{i % 10}.0,0.1,0.2,0.3,0.0,0.1,-9.8,0.01,0.02,0.03",
        "VNYMR,,,,,,,,,,,,",
        f"PASHR,{tod},{i % 360}.0,T,{i % 10}.0,{i % 5}.0,0.0,0.1,0.1,0.2,1,0",
        f"PXYZA,{i},proprietary",
        "WIMWV,120.0,R,10.0,N,A",
        f"GPGGA,{tod},{lat},N,05322.14,E,1,08,1.0,10.0,M,0.0,M,,*junk",  # '*' in payload
    ]
    text = with_checksum(shapes[kind % len(shapes)])
    v = (i * 31 + kind) % 23
    if v == 0:
        text = text[:-2] + text[-2:].lower()
    elif v == 1:
        text = text[:-2] + ("00" if text[-2:] != "00" else "11")
    elif v == 2:
        text = text[:-3]  # no checksum
    elif v == 3:
        text = text[: len(text) // 2]  # truncated
    elif v == 4:
        text = tag_block("center") + text
    elif v == 5:
        text = text + " "
    return text


def varied_log(n: int, seed: int) -> bytes:
    rnd = random.Random(seed)
    lines = []
    for i in range(n):
        kind = rnd.randrange(0, 40)
        line = _line(i, kind)
        lines.append(line)
        if rnd.random() < 0.05:
            lines.append(line)  # repeated sentence
        if rnd.random() < 0.02:
            lines.append(_line(max(i - 30, 0), kind))  # time going back
    return ("\r\n".join(lines) + "\r\n").encode("latin-1")


def ingest_both(data: bytes, **kw) -> tuple:
    d = Path(tempfile.mkdtemp(prefix="ingest-fast-"))
    (d / "in.log").write_bytes(data)
    out = []
    for fast in (True, False):
        bag = d / ("fast" if fast else "reference") / "bag"
        ing = ingest.Ingest(bag, ingest.Settings(**kw), fast_parse=fast)
        ing.add_file(d / "in.log")
        summ = ing.close()
        summ.pop("inputs")
        with bagmod.BagReader(bag) as r:
            msgs = [(t, n, bytes(raw)) for t, n, raw in r.messages()]
            meta = {k: v for k, v in r.info.items() if k != "relative_file_paths"}
        out.append(
            (summ, msgs, meta, dict(ing.fast.counts, fused=ing.fast.fused) if ing.fast else None)
        )
    return out


def test_the_fast_parse_is_the_reference_byte_for_byte():
    (fs, fm, fmeta, counts), (rs, rm, rmeta, _) = ingest_both(varied_log(6000, 1))
    assert fs == rs
    assert fm == rm
    assert fmeta == rmeta
    # not vacuous: parsed messages of every type, most sentences fast, some not
    types = {t for t in fs["drivers"]}
    assert {"gnss", "compass", "imu", "sonar:center"} <= types
    assert counts["fused"] > 0 and counts["fused"] + counts["fast"] > 3 * counts["reference"] > 0


def test_the_fast_parse_with_missing_checksums_accepted():
    (fs, fm, _, _), (rs, rm, _, _) = ingest_both(varied_log(1500, 2), accept_missing_checksum=True)
    assert fs == rs and fm == rm


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.integers(0, 400), st.integers(0, 39)), min_size=1, max_size=120))
def test_any_mix_of_the_shapes_parses_the_same(items):
    data = ("\n".join(_line(i, k) for i, k in items) + "\n").encode("latin-1")
    (fs, fm, _, _), (rs, rm, _, _) = ingest_both(data)
    assert fs == rs and fm == rm


def test_the_fast_parse_on_the_real_logs():
    for log in sorted(FIELD.glob("*/*.log")):
        (fs, fm, _, _), (rs, rm, _, _) = ingest_both(log.read_bytes())
        assert fs == rs and fm == rm, log.name


def test_add_file_puts_the_gc_threshold_back(tmp_path):
    import gc

    import pytest

    before = gc.get_threshold()
    (tmp_path / "in.log").write_bytes(varied_log(200, 3))
    ing = ingest.Ingest(tmp_path / "bag")
    ing.add_file(tmp_path / "in.log")
    assert gc.get_threshold() == before
    with pytest.raises(FileNotFoundError):
        ing.add_file(tmp_path / "missing.log")
    assert gc.get_threshold() == before
    ing.close()
