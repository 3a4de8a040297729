"""The chain after ingest, on the real powerboat log (data/field/gpsd/SOURCE.md): report
with lines found in the track (no plan in the bag), and bathy from its DPT soundings
placed by gnss/fix. Plus the line finder on a made-up lawnmower track (simulated)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from morvarid_ingest import ingest
from morvarid_report import bathy, report, tracklines

HUMMINBIRD = Path(__file__).parent / "data" / "field" / "gpsd" / "humminbird-M37.log"


@pytest.fixture(scope="module")
def field_bag(tmp_path_factory):
    out = tmp_path_factory.mktemp("field") / "bag"
    ing = ingest.Ingest(out)
    ing.add_file(HUMMINBIRD)
    ing.close()
    return out


def test_report_finds_the_straight_run_of_a_field_track(field_bag, capsys):
    run = report.load_run(field_bag)
    assert run.plan is None and run.source == "field" and not run.simulated
    assert len(run.lines) == 1  # 30 s up the Connecticut River at 5 kn, heading ~080
    (line,) = run.lines
    assert 60 < line.length < 110
    assert math.degrees(line.heading) == pytest.approx(90 - 80, abs=8)  # ENU: ~10 deg
    rep = report.analyse(run)
    st = rep.lines[0].estimate
    assert st.n > 10 and abs(st.mean) < 1.0 and st.rmse < 2.0  # offsets from its own fit
    assert report.main([str(field_bag)]) == 0
    text = capsys.readouterr().out
    assert "from the track (best-fit straight runs)" in text and "gnss/fix" in text
    assert report.main([str(field_bag), "--min-line-length", "500"]) == 1  # none that long


def test_bathy_maps_the_field_soundings(field_bag, tmp_path):
    out = tmp_path / "bathy"
    assert bathy.main([str(field_bag), "--out", str(out), "--json"]) == 0
    rep = json.loads((out / "report.json").read_text())
    text = json.dumps(rep)
    assert "gnss/fix" in text  # the note: placed by the fixes, no EKF
    # a real boat's soundings are labelled recorded, even with the default (simulated
    # boat's) vessel file, which the report names as such
    assert rep["simulated"] is False
    assert "SIMULATED" not in (out / "soundings.csv").read_text()
    rows = [r for r in (out / "soundings.csv").read_text().splitlines() if r[:1] != "#"]
    assert len(rows) > 30  # 33 DPT soundings
    header = rows[0].split(",")
    lat = [r.split(",")[header.index("lat")] for r in rows[1:]]
    lat = [float(v) for v in lat if v]
    assert len(lat) > 25
    assert all(44.43 < v < 44.44 for v in lat)  # on the river, in the bag's own datum


def test_line_finder_on_a_lawnmower_track():
    """Simulated: four 200 m lines 20 m apart joined by half-circle turns."""
    pts = []
    for k in range(4):
        xs = np.arange(0, 200, 2.0)
        y = 20.0 * k + np.sin(xs / 15.0) * 0.5
        pts += list(zip(xs if k % 2 == 0 else xs[::-1], y, strict=True))
        c = (200.0, 20 * k + 10) if k % 2 == 0 else (0.0, 20 * k + 10)
        for a in np.linspace(-math.pi / 2, math.pi / 2, 15)[1:-1]:
            sx = math.cos(a) * 10 if k % 2 == 0 else -math.cos(a) * 10
            pts.append((c[0] + sx, c[1] + math.sin(a) * 10))
    xy = np.asarray(pts)
    lines = tracklines.find_lines(np.arange(len(xy)), xy[:, 0], xy[:, 1], 100.0, 10.0)
    assert len(lines) == 4
    assert [round(math.degrees(ln.heading)) % 360 for ln in lines] == [0, 180, 0, 180]
    assert all(195 < ln.length < 210 for ln in lines)  # into the turns' first metres
    assert [round(ln.start[1]) for ln in lines] == [0, 20, 40, 60]


def test_replay_takes_the_field_bags_datum_unless_set(field_bag, tmp_path):
    import io

    from morvarid_bag import bag as bagmod
    from morvarid_bringup import cli
    from morvarid_bringup.profiles import apply_overrides, bind_arguments, load_profile

    lat, lon, _ = bagmod.bag_datum(field_bag)
    assert 44.43 < lat < 44.44 and -71.68 < lon < -71.67  # the first fix, on the river
    prof = bind_arguments(load_profile("replay"), {"bag": str(field_bag)})
    out = io.StringIO()
    sets = cli.bag_datum_sets(prof, {"bag": str(field_bag)}, [], out)
    assert "from the bag's morvarid.datum" in out.getvalue()
    p = apply_overrides(prof, sets)
    assert (p.nodes["ekf"].set["datum_lat"], p.nodes["ekf"].set["datum_lon"]) == (lat, lon)
    custom = p.nodes["recorder"].set["custom_data"]
    assert custom.startswith("morvarid.replay_of=") and f"morvarid.datum={lat!r};{lon!r}" in custom
    given = ["ekf.datum_lat=10.5", "ekf.datum_lon=20.25"]  # a --set wins
    out = io.StringIO()
    p = apply_overrides(prof, cli.bag_datum_sets(prof, {"bag": str(field_bag)}, given, out) + given)
    assert "from --set" in out.getvalue()
    assert (p.nodes["ekf"].set["datum_lat"], p.nodes["ekf"].set["datum_lon"]) == (10.5, 20.25)
    assert "morvarid.datum=10.5;20.25" in p.nodes["recorder"].set["custom_data"]
    sim = tmp_path / "sim"  # a bag without a datum: the EKF's parameter file's
    w = bagmod.BagWriter(sim)
    w.close()
    out = io.StringIO()
    assert cli.bag_datum_sets(prof, {"bag": str(sim)}, [], out) == []
    assert "from its parameter file" in out.getvalue()


@pytest.mark.parametrize(
    "log", ["gpsd/pypilot.log", "signalk/n2kd-183-merrimac.log", "signalk/nais300-merrimac.log"]
)
def test_report_and_bathy_on_the_real_logs_without_positions(log, tmp_path, capsys):
    """The other real recordings carry no position (an autopilot's heading and attitude,
    a gateway's heading, wind and depth, an AIS transponder): report and bathy say so
    and end with an error code, they do not crash."""
    out = tmp_path / "bag"
    ing = ingest.Ingest(out)
    ing.add_file(HUMMINBIRD.parent.parent / log)
    assert ing.close()["fixes"] == 0
    assert report.main([str(out)]) == 1
    assert bathy.main([str(out), "--out", str(tmp_path / "bathy")]) == 1
    err = capsys.readouterr().err
    assert "odometry" in err or "gnss/fix" in err or "sounding" in err, err
