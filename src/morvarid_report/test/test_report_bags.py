"""The shipped bags (``bags/``): simulated, labelled, small, and showing Table 3's pattern.

``bags/README.md`` documents the four simulated re-enactments of the paper's Caspian
trials and holds, between its table markers, the report of each bag beside Table 3
(written by ``bags/make_bags.py``). These tests read the bags with ``morvarid report``
and check (a) the labels and sizes, (b) the pattern the README claims, in the project's
port convention (+ to port of each line's direction): a constant offset of metres,
negative on the West->East lines and positive on the East->West line, larger on the
West->East lines, with an SD of some tenths of a metre, within bounds of Table 3, and
(c) that the README's table is the report of the bags as shipped.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from morvarid_bag import bag
from morvarid_report import report

ROOT = Path(__file__).resolve().parents[3]
BAGS = ROOT / "bags"
README = BAGS / "README.md"
RUNS = (1, 2, 3, 4)
MAX_BYTES = 5_000_000
# Table 3 (digest): per run, per line, the mean offset (m)
TABLE3_MEAN = {
    1: (-5.267, 2.635, -5.174),
    2: (-4.705, 1.108, -4.415),
    3: (-1.588, 0.825, -1.869),
    4: (-3.093, 1.204, -2.961),
}


def bag_path(n: int) -> Path:
    return BAGS / f"sim_caspian_run{n}"


@pytest.fixture(scope="module")
def reports():
    out = {}
    for n in RUNS:
        assert bag_path(n).is_dir(), f"{bag_path(n)} missing: run bags/make_bags.py"
        out[n] = report.analyse(report.load_run(bag_path(n)))
    return out


def readme_rows() -> dict:
    """{(run, line): {column: value}} of the README's report table."""
    text = README.read_text()
    table = text.split("<!-- bag-table:begin -->", 1)[1].split("<!-- bag-table:end -->", 1)[0]
    lines = [ln for ln in table.splitlines() if ln.startswith("|")]
    header_at = next(i for i, ln in enumerate(lines) if "Table 3 mean" in ln)
    names = [c.strip() for c in lines[header_at].strip("|").split("|")]
    rows = {}
    for ln in lines[header_at + 2 :]:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        if len(cells) != len(names):
            break
        row = dict(zip(names, cells, strict=True))
        rows[(int(row["run"]), int(row["line"]))] = row
    return rows


def test_bags_are_simulated_labelled_and_small():
    assert "simulated" in README.read_text().lower()
    for n in RUNS:
        path = bag_path(n)
        assert path.name.startswith("sim_")
        size = sum(p.stat().st_size for p in path.iterdir())
        assert size < MAX_BYTES, f"{path}: {size} bytes"
        meta = bag.read_metadata(path)
        assert meta["custom_data"]["morvarid.source"] == "simulated"
        assert "simulated" in meta["custom_data"]["morvarid.scenario"]
        assert meta["ros_distro"] == "jazzy"
        with bag.BagReader(path) as r:
            assert r.simulated
            assert r.find("sim/ground_truth") and r.find("odometry/filtered")
            assert "morvarid.replay_sets" in r.custom_data


def test_report_shows_the_table3_pattern(reports):
    for n, rep in reports.items():
        assert rep.run.simulated and "[SIMULATED run]" in report.header(rep)
        assert [ln.direction for ln in rep.lines] == ["W->E", "E->W", "W->E"]
        means = [ln.estimate.mean for ln in rep.lines]
        for ln in rep.lines:
            s = ln.estimate
            assert s.n > 500
            # a constant offset: the whole line on one side, the SD some tenths of a metre
            assert 0.15 <= s.sd <= 0.8, (n, ln.index, s)
            assert s.rmse == pytest.approx((s.mean**2 + s.sd**2) ** 0.5, rel=1e-9)
            assert abs(s.mean) > s.sd, (n, ln.index, s)
            # within a metre of the paper's mean for that run and line
            assert s.mean == pytest.approx(TABLE3_MEAN[n][ln.index], abs=1.0), (n, ln.index)
        # signs by direction, as Table 3 prints them: - on West->East, + on East->West
        assert means[0] < -0.5 and means[2] < -0.5 and means[1] > 0.5, (n, means)
        # and larger on the West->East lines (the body-fixed starboard part)
        assert min(-means[0], -means[2]) > means[1], (n, means)
        # the true offset (the simulated truth) has the same pattern
        true = [ln.truth.mean for ln in rep.lines]
        assert true[0] < -0.5 and true[2] < -0.5 and true[1] > 0.2, (n, true)
    # run 3 is the smallest offset, run 1 the largest (as in Table 3)
    rmse = {n: sum(ln.estimate.rmse for ln in rep.lines) for n, rep in reports.items()}
    assert min(rmse, key=rmse.get) == 3 and max(rmse, key=rmse.get) == 1


def test_fixed_frame_reading_is_a_set_to_the_south(reports):
    """In the fixed (North-positive) frame the same bags are South of every line."""
    for n in RUNS:
        fixed = report.analyse(reports[n].run, frame="fixed")
        assert fixed.frame == "fixed"
        for a, b in zip(fixed.lines, reports[n].lines, strict=True):
            sign = 1.0 if b.direction == "W->E" else -1.0
            assert a.estimate.mean == pytest.approx(sign * b.estimate.mean)
            assert a.estimate.mean < 0.0


def test_readme_table_is_the_report_of_the_shipped_bags(reports):
    rows = readme_rows()
    assert set(rows) == {(n, k) for n in RUNS for k in (1, 2, 3)}
    for n, rep in reports.items():
        for ln in rep.lines:
            row = rows[(n, ln.index + 1)]
            assert row["dir"] == ln.direction
            for col, value in (("mean", ln.estimate.mean), ("SD", ln.estimate.sd),
                               ("RMSE", ln.estimate.rmse)):  # fmt: skip
                assert float(row[col]) == pytest.approx(value, abs=0.0015), (n, ln.index, col)
            assert float(row["Table 3 mean"]) == pytest.approx(TABLE3_MEAN[n][ln.index])
    assert re.search(r"\| 1 \| `sim_caspian_run1/` \|", README.read_text())
