"""`morvarid launch replay BAG --reparse` on an ingested real log (the powerboat of
data/field/gpsd/SOURCE.md): the drivers re-parse its raw sentences, the graph runs in
the bag's own datum (no --set), the EKF starts from the course over ground (this boat
logged no heading sentence) and publishes odometry/filtered, the recorder records the
re-run, and the report finds the line in the EKF's track."""

import math
from pathlib import Path

import pytest

from morvarid_bag import bag as bagmod
from morvarid_ingest import ingest
from morvarid_report import bathy, report

HUMMINBIRD = Path(__file__).parent / "data" / "field" / "gpsd" / "humminbird-M37.log"


def test_replay_reparse_of_a_field_bag_runs_the_ekf(launch, tmp_path):
    field = tmp_path / "field"
    ing = ingest.Ingest(field)
    ing.add_file(HUMMINBIRD)
    summary = ing.close()
    lat, lon = summary["datum"]
    # rate 2, not 4: at load the EKF (timer odometry, heading from the course) broke the
    # track into pieces shorter than a line in one suite run
    run = launch("replay", str(field), "--reparse", "true", "--rate", "2")
    rc = run.wait(240.0)
    out = run.output()
    assert rc == 0, out[-3000:]
    assert f"EKF datum {lat:.7f},{lon:.7f} from the bag's morvarid.datum" in out
    ekf_log = "".join(p.read_text(errors="replace") for p in (run.run_dir / "logs").glob("ekf*"))
    assert "started, heading from the course over ground" in ekf_log, ekf_log[-3000:]
    assert f"map datum {lat:.7f}, {lon:.7f}" in ekf_log
    with bagmod.BagReader(run.run_dir / "bag") as r:
        n_fix = r.counts.get(r.find("gnss/fix"), 0)
        odom = r.find("odometry/filtered")
        assert odom is not None and r.counts[odom] > 20
        first = None
        for _, _, raw in r.messages([odom]):
            first = r.decode(odom, raw)
            break
    assert n_fix >= 0.8 * summary["fixes"]  # re-parsed fixes (best effort: most of them)
    # the EKF's map origin is the bag's datum, the first fix: it starts within metres
    p = first.pose.pose.position
    assert math.hypot(p.x, p.y) < 50.0
    rep = report.analyse(report.load_run(run.run_dir / "bag"))
    assert len(rep.lines) == 1 and rep.lines[0].estimate.n > 10, [ln.as_dict() for ln in rep.lines]
    assert rep.lines[0].estimate.rmse < 5.0  # m from its own best-fit line
    # the re-run's recording carries its map datum: bathy places the EKF's soundings
    # on the river (not at the default Caspian datum)
    assert bagmod.bag_datum(run.run_dir / "bag")[:2] == pytest.approx((lat, lon), abs=1e-8)
    out_dir = tmp_path / "bathy"
    assert bathy.main([str(run.run_dir / "bag"), "--out", str(out_dir)]) == 0
    rows = [r for r in (out_dir / "soundings.csv").read_text().splitlines() if r[:1] != "#"]
    header = rows[0].split(",")
    lats = [float(v) for v in (r.split(",")[header.index("lat")] for r in rows[1:]) if v]
    assert len(lats) > 20 and all(44.43 < v < 44.44 for v in lats)
