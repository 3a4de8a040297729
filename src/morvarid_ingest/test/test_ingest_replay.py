"""`morvarid launch replay BAG --reparse` on an ingested real log (the powerboat of
data/field/gpsd/SOURCE.md): the drivers re-parse its raw sentences, the graph runs in
the bag's datum, the recorder records the re-run, and the report finds the line in the
re-parsed track. This boat logged no heading sentence: the EKF does not start without a
heading (it says so in the run's health line) - nothing in the chain fails."""

from pathlib import Path

from morvarid_bag import bag as bagmod
from morvarid_ingest import ingest
from morvarid_report import report

HUMMINBIRD = Path(__file__).parent / "data" / "field" / "gpsd" / "humminbird-M37.log"


def test_replay_reparse_of_a_field_bag_runs_the_ekf(launch, tmp_path):
    field = tmp_path / "field"
    ing = ingest.Ingest(field)
    ing.add_file(HUMMINBIRD)
    summary = ing.close()
    lat, lon = summary["datum"]
    run = launch(
        "replay", str(field), "--reparse", "true", "--rate", "4",
        "--set", f"ekf.datum_lat={lat}", "--set", f"ekf.datum_lon={lon}",
    )  # fmt: skip
    rc = run.wait(240.0)
    assert rc == 0, run.output()[-3000:]
    assert "waiting for a GNSS fix and a heading" in run.output()
    with bagmod.BagReader(run.run_dir / "bag") as r:
        n_fix = r.counts.get(r.find("gnss/fix"), 0)
        assert r.find("odometry/filtered") is None or not r.counts[r.find("odometry/filtered")]
    assert n_fix >= 0.8 * summary["fixes"]  # re-parsed fixes (best effort: most of them)
    rep = report.analyse(report.load_run(run.run_dir / "bag"))
    assert len(rep.lines) == 1 and rep.lines[0].estimate.n > 10
    assert rep.lines[0].estimate.rmse < 5.0  # m from its own best-fit line
