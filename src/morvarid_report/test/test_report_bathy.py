"""`morvarid bathy`: bags in, survey products out (SIMULATED bags only)."""

from __future__ import annotations

import json

import numpy as np

from morvarid_bag import synthetic
from morvarid_report import bathy


def test_bathy_on_a_simulated_bag_with_sonars_writes_the_products(tmp_path):
    bag_dir = tmp_path / "bag"
    synthetic.write_survey_bag(bag_dir, n_lines=2, length=60.0, sensors=True)
    out = tmp_path / "out"
    assert bathy.main([str(bag_dir), "--out", str(out), "--resolution", "2"]) == 0
    rep = json.loads((out / "report.json").read_text())
    assert rep["simulated"] is True and rep["label"].startswith("SIMULATED")
    assert rep["datums"]["horizontal"].endswith("(EPSG:32639)")
    s = rep["soundings"]
    assert s["total"] > 100 and set(s["by_sounder"]) == {"port", "center", "stbd"}
    # the bag's sounders publish 12.0 m = 11.7 m below the transducer + the driver's
    # 0.3 m offset: the chain gives 12.0 m below the surface (draft once, not 12.3)
    assert abs(s["depth_m"]["median"] - 12.0) < 1e-6
    assert rep["s44"]["coverage"]["order_allowed"] in ("1b", "2", None)
    for name in ("soundings.csv", "grid.tif", "grid_cube.tif", "surface.tif", "report.json", "depth.png",
                 "coverage.png"):  # fmt: skip
        assert (out / name).stat().st_size > 0
    assert rep["grid"]["method"] == "uncertainty-weighted mean"
    assert rep["grid_cube"]["method"].startswith("CUBE")
    lines = (out / "soundings.csv").read_text().splitlines()
    assert lines[0].startswith("# SIMULATED")
    assert len(lines) - 3 == s["total"]
    # the same bag and configuration give the same bytes (the BAG too: its HDF5 object
    # times are set to the survey's start)
    again = tmp_path / "again"
    assert bathy.main([str(bag_dir), "--out", str(again), "--resolution", "2"]) == 0
    names = ("soundings.csv", "grid.tif", "grid_cube.tif", "surface.tif", "report.json")
    for name in (*names, "grid.bag"):
        assert (out / name).read_bytes() == (again / name).read_bytes(), name


def test_bathy_on_a_bag_without_sonars_says_why_and_writes_nothing(tmp_path, capsys):
    bag_dir = tmp_path / "bag"
    synthetic.write_survey_bag(bag_dir, n_lines=1, length=30.0, sensors=False)
    out = tmp_path / "out"
    assert bathy.main([str(bag_dir), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "no sonar/<name>/depth topics" in err and "nothing written" in err
    assert not out.exists()


def test_bathy_refuses_a_bad_vessel_file(tmp_path, capsys):
    bad = tmp_path / "vessel.yaml"
    bad.write_text("vessel: {name: x, simulated: true}\ntransducers: {}\n")
    assert bathy.main(["nobag", "--out", str(tmp_path / "o"), "--config", str(bad)]) == 2
    assert "transducers" in capsys.readouterr().err
    assert np.isfinite(bathy.default_datum()[0])


def test_bathy_reads_the_raw_sonar_sentences_when_the_depth_topics_are_absent(tmp_path):
    from morvarid_bag import bag as bagmod

    full = tmp_path / "full"
    synthetic.write_survey_bag(full, n_lines=1, length=40.0, sensors=True)
    bag_dir = tmp_path / "nmea_only"
    with bagmod.BagReader(full) as r, bagmod.BagWriter(bag_dir, custom_data=r.custom_data) as w:
        keep = [t for t in r.types if not t.endswith("/depth")]
        for t in keep:
            w.add_topic(t, r.types[t], r.offered_qos(t))
        for topic, log_ns, raw in r.messages(keep):
            w.write(topic, log_ns, raw)
    out = tmp_path / "out"
    assert bathy.main([str(bag_dir), "--out", str(out), "--method", "mean"]) == 0
    rep = json.loads((out / "report.json").read_text())
    # SDDBT ... 12.0 M: 12.0 m below the transducer, + the 0.3 m draft once
    assert abs(rep["soundings"]["depth_m"]["median"] - 12.3) < 1e-6
    assert any("sonar/nmea" in n for n in rep["notes"])


def test_raw_sonar_sentences_go_through_the_replay_reparser_and_check_the_dpt_offset():
    """``sonar/nmea`` lines (TAG block + DBT/DPT) give depths below the transducer by the
    drivers' own mapping; a DPT offset of 0 against the vessel file's 0.3 m draft is
    noted; a DPT without a bottom is counted, not a crash. (A small in-memory reader
    stands in for the bag: the String messages of one topic.)"""
    from types import SimpleNamespace

    from morvarid_bathy import vessel
    from morvarid_common.framing import tag_block, with_checksum

    lines = [
        tag_block("port") + with_checksum("SDDPT,5.50,0.0"),
        tag_block("center") + with_checksum("SDDBT,19.0,f,5.79,M,3.2,F"),
        tag_block("stbd") + with_checksum("SDDPT,,0.3"),
        tag_block("nobody") + with_checksum("SDDBT,19.0,f,5.79,M,3.2,F"),
    ]

    class Reader:
        def messages(self, topics):
            for i, text in enumerate(lines):
                yield topics[0], (i + 1) * 10**9, text

        def decode(self, topic, raw):
            return SimpleNamespace(data=raw)

    notes = []
    got = bathy._nmea_pings(Reader(), "sonar/nmea", vessel.load(vessel.default_path()), notes)
    assert set(got) == {"port", "center"}
    assert got["port"][1][0] == 5.5 and got["port"][0][0] == 1.0
    assert got["center"][1][0] == 5.79
    assert any("port: the sounder's DPT offset 0.00 m differs" in n for n in notes)
    assert any("1 sentences without a usable depth" in n for n in notes)
