"""Ingest of real recordings (data/field/*/SOURCE.md) and of logger-written variants.

Each real log goes through ``morvarid ingest``; the bag is labelled field, carries the
inputs' sha256 and the settings, and every quirk the log shows is named in the summary.
The replay's re-parser (``replay.Reparser``, what ``--reparse`` runs) fed the bag's raw
topics gives the same fixes as the bag's parsed gnss/fix.
"""

import gzip
import hashlib
import json
from pathlib import Path

import pytest
from morvarid_bag.replay import RAW_TOPICS, Reparser
from morvarid_common import contract
from morvarid_common.framing import with_checksum

from morvarid_bag import bag as bagmod
from morvarid_ingest import cdr, ingest

FIELD = Path(__file__).parent / "data" / "field"
HUMMINBIRD = FIELD / "gpsd" / "humminbird-M37.log"


def run_ingest(tmp_path, files, **kw):
    out = tmp_path / "bag"
    ing = ingest.Ingest(out, ingest.Settings(**kw))
    for f in files:
        ing.add_file(f)
    return out, ing.close()


def test_humminbird_powerboat_log(tmp_path):
    out, s = run_ingest(tmp_path, [HUMMINBIRD])
    assert s["devices"]["gnss"]["backward_jumps"] == 1  # 194124 -> 194111 (the file's note)
    assert s["devices"]["gnss"]["max_backward_s"] == pytest.approx(13.0)
    assert s["quirks"]["time_backwards"] == 1
    assert s["quirks"]["comment_lines"] == 11  # the '#' header lines
    assert s["devices"]["sonar_center"]["types"] == {"DPT": 33, "MTW": 16}
    assert s["fixes"] == 32
    with bagmod.BagReader(out) as r:
        assert r.custom_data[bagmod.SOURCE_KEY] == "field" and not r.simulated
        inputs = json.loads(r.custom_data["morvarid.ingest.inputs"])
        assert inputs[0]["sha256"] == hashlib.sha256(HUMMINBIRD.read_bytes()).hexdigest()
        assert json.loads(r.custom_data["morvarid.ingest.settings"])["gap"] == 2.0
        lat, lon = (float(v) for v in r.custom_data["morvarid.datum"].split(","))
        assert lat == pytest.approx(44.4352, abs=1e-3) and lon == pytest.approx(-71.676, abs=1e-3)
        for rel in (
            contract.GNSS_FIX,
            contract.GNSS_VEL,
            contract.sonar_depth("center"),
            contract.SONAR_WATER_TEMPERATURE,
            contract.GNSS_NMEA,
            contract.SONAR_NMEA,
        ):
            assert r.find(rel), rel  # fmt: skip
        stamps = [t for _, t, _ in r.messages([r.find(contract.GNSS_NMEA)])]
        assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
        # the replay's re-parser on the raw topics gives the bag's fixes
        rp = Reparser()
        raw = [r.find(t) for t in RAW_TOPICS if r.find(t)]
        fixes = 0
        for topic, t, data in r.messages(raw):
            dev = RAW_TOPICS[bagmod.relative_name(topic)]
            for rel, msg in rp.feed(dev, cdr.string_from_cdr(data), t * 1e-9):
                fixes += rel == contract.GNSS_FIX and msg.status.status >= 0
        assert fixes == s["fixes"]
        depths = r.counts[r.find(contract.sonar_depth("center"))]
        assert depths == 33


def test_signalk_gateway_log_without_time(tmp_path):
    out, s = run_ingest(tmp_path, [FIELD / "signalk" / "n2kd-183-merrimac.log"])
    d = s["devices"]
    assert d["compass"]["types"] == {"HDG": 16, "HDM": 31}
    assert d["compass"]["talkers"] == {"04": 31, "24": 16}  # NMEA 2000 gateway talkers
    assert d["sonar_center"]["types"] == {"DBS": 2, "DBT": 2}
    assert d["other"]["types"] == {"MWV": 19}
    assert s["quirks"]["no_time"] == 1 and s["quirks"]["repeated_sentences"] > 0
    assert s["quirks"]["numeric_talkers"] == 3 and s["quirks"]["multiplexed_talkers"] == 3
    assert s["drivers"]["compass"]["good"] == 47
    with bagmod.BagReader(out) as r:
        assert r.counts[r.find(contract.COMPASS_HEADING)] > 0
        assert r.counts[r.find(contract.FIELD_NMEA)] == 19


def test_ais_transponder_log(tmp_path):
    _, s = run_ingest(tmp_path, [FIELD / "signalk" / "nais300-merrimac.log"])
    assert s["devices"]["ais"]["sentences"] == 26
    assert s["devices"]["ais"]["types"] == {"AIVDM": 24, "AIVDO": 2}
    assert s["devices"]["other"]["types"] == {"SSD": 1, "TXT": 1, "VSD": 1}


def test_pypilot_attitude_through_a_device_map(tmp_path):
    dm = tmp_path / "map.yaml"
    dm.write_text("fields:\n"
                  "  - {sentence: XDR, match: {3: PTCH}, device: imu, pitch: 1}\n"
                  "  - {sentence: XDR, match: {3: ROLL}, device: imu, roll: 1}\n")  # fmt: skip
    out, s = run_ingest(tmp_path, [FIELD / "gpsd" / "pypilot.log"], device_map=str(dm))
    assert s["devices"]["compass"]["types"] == {"HDM": 7, "ROT": 7}
    assert s["devices"]["imu"]["types"] == {"XDR": 15}
    with bagmod.BagReader(out) as r:
        imu = [r.decode(t, raw) for t, _, raw in r.messages([r.find(contract.IMU_DATA)])]
        assert len(imu) == 15
        assert r.counts[r.find(contract.COMPASS_HEADING)] == 7


def logger_variants(tmp_path) -> list[Path]:
    """The humminbird sentences as loggers write them: prefixes, TAG blocks, CR/CRLF
    mixed, glued lines, garbage, gzip (the sentences themselves unchanged)."""
    lines = [ln for ln in HUMMINBIRD.read_text().splitlines() if ln.startswith("$")][:60]
    t0 = 1158435661  # 2006-09-16T19:41:01Z
    files = []
    p = tmp_path / "iso.log"
    p.write_text("".join(f"2006-09-16T19:41:{i // 4 + 1:02d}.{(i % 4) * 25:02d}Z;{s}\r\n"
                         for i, s in enumerate(lines)))  # fmt: skip
    files.append(p)
    p = tmp_path / "epoch.log"
    p.write_bytes("".join(f"{t0 + i * 0.25:.3f} {s}{chr(13) if i % 3 else chr(10)}"
                          for i, s in enumerate(lines)).encode())  # fmt: skip
    files.append(p)
    p = tmp_path / "clock.log.gz"
    body = "".join(
        f"[19:41:{i // 4 + 1:02d}.{(i % 4) * 25:02d}], {s}\n" for i, s in enumerate(lines)
    )
    p.write_bytes(gzip.compress(body.encode()))
    files.append(p)
    p = tmp_path / "tag.log"
    tags = "".join("\\" + with_checksum(f"c:{(t0 + i) * 1000}")[1:] + "\\" + s + "\n"
                   for i, s in enumerate(lines))  # fmt: skip
    p.write_text(tags)
    files.append(p)
    p = tmp_path / "dirty.log"
    glued = "".join(lines[i] + lines[i + 1] + "\n" for i in range(0, 40, 2))
    p.write_bytes(b"\x00\xff\xfe junk\r\n" + glued.encode() + b"$INDPT,2.2,0.0*4" + b"\n"
                  + b"$INRMC,194101,A,4426.1130,N\n" + b"\x89\xfa$INGGA,bad*00\r\n")  # fmt: skip
    files.append(p)
    return files


def test_logger_formats_all_read(tmp_path):
    for f in logger_variants(tmp_path):
        out, s = run_ingest(tmp_path / f.stem, [f])
        kept = sum(d["sentences"] for d in s["devices"].values())
        assert s["fixes"] > 0, f.name
        with bagmod.BagReader(out) as r:
            stamps = [t for _, t, _ in r.messages([r.find(contract.GNSS_NMEA)])]
            assert stamps == sorted(stamps)
            if f.name != "dirty.log":
                assert kept == 60, f.name
                assert 1158435660e9 < stamps[0] < 1158435700e9, f.name  # the logger's clock
        if f.name == "iso.log":
            assert s["prefixes"] == {"abs": 60}
        if f.name == "epoch.log":
            assert s["quirks"]["mixed_line_endings"] == 1
        if f.name == "clock.log.gz":
            assert s["quirks"]["gzip"] == 1 and s["prefixes"] == {"tod": 60}
        if f.name == "tag.log":
            assert s["tag_blocks"] == 60
        if f.name == "dirty.log":
            assert kept == 40 and s["glued_lines"] == 20
            q = s["quirks"]
            assert q["glued_sentences"] == 20 and q["junk_bytes"] > 0
            assert q["truncated"] == 1 and q["no_checksum"] == 1 and q["bad_checksum"] == 1


def test_cli_prints_the_summary(tmp_path, capsys):
    from morvarid_bringup import cli

    assert cli.main(["ingest", str(HUMMINBIRD), "--out", str(tmp_path / "b"), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["fixes"] == 32
    assert cli.main(["ingest", str(tmp_path / "none.log"), "--out", str(tmp_path / "c")]) == 2
