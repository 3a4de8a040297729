"""Spec checking and point expansion: stable ids, seeds derived from the spec."""

from __future__ import annotations

import copy

import pytest
from morvarid_campaign.points import expand
from morvarid_campaign.spec import SpecError, load_spec, spec_from_dict


def test_grid_expands_to_the_product_times_replicates(sweep_spec):
    pts = expand(sweep_spec)
    assert len(pts) == 2 * 2 * 2 * 2
    assert [p.index for p in pts] == list(range(16))
    assert len({p.id for p in pts}) == 16
    assert len({p.seed for p in pts}) == 16
    p = pts[0]
    assert p.params == {
        "algorithm": "los",
        "current_north": 0.0,
        "misalignment_deg": 0.0,
        "replicate": 0,
    }
    assert p.args["seed"] == p.seed and p.args["lines"] == 1 and p.args["estimator"] is False


def test_ids_and_seeds_are_stable_and_follow_the_point_not_its_place(small_sweep):
    a = {
        p.params["algorithm"] + str(p.params): (p.id, p.seed)
        for p in expand(spec_from_dict(small_sweep()))
    }
    d = small_sweep()
    d["sweep"]["parameters"]["algorithm"] = ["alos", "los"]  # other order, same points
    b = {p.params["algorithm"] + str(p.params): (p.id, p.seed) for p in expand(spec_from_dict(d))}
    assert a == b
    d = small_sweep(length=30.0)  # a changed fixed parameter: new points, nothing reused
    c = {p.id for p in expand(spec_from_dict(d))}
    assert not c & {v[0] for v in a.values()}
    d = small_sweep()
    d["seed"] = 8  # another campaign seed: other seeds
    assert not {p.seed for p in expand(spec_from_dict(d))} & {v[1] for v in a.values()}


def test_random_sweep_draws_are_reproducible_and_in_range():
    d = {
        "seed": 3,
        "sweep": {
            "mode": "random",
            "samples": 20,
            "parameters": {
                "algorithm": {"choice": ["los", "ilos"]},
                "current_speed": {"uniform": [0.0, 0.3]},
                "current_direction_deg": {"uniform": [0.0, 360.0]},
            },
            "fixed": {"mission": None, "lines": 1, "length": 25.0},
        },
    }
    a, b = expand(spec_from_dict(d)), expand(spec_from_dict(copy.deepcopy(d)))
    assert [p.to_dict() for p in a] == [p.to_dict() for p in b]
    for p in a:
        assert 0.0 <= p.params["current_speed"] <= 0.3
        speed = (p.args["current_east"] ** 2 + p.args["current_north"] ** 2) ** 0.5
        assert speed == pytest.approx(p.params["current_speed"])
        assert "current_speed" not in p.args
    assert len({p.params["algorithm"] for p in a}) == 2


def test_the_default_mission_file_is_read_by_the_driver(small_sweep):
    d = small_sweep()
    del d["sweep"]["fixed"]["mission"]
    (p, *_) = expand(spec_from_dict(d))
    assert "corners" in p.args["mission"]  # the file's text: a Ray node needs no file


@pytest.mark.parametrize(
    "edit, reason",
    [
        (lambda d: d["sweep"]["parameters"].update(wind=[1]), "unknown parameter 'wind'"),
        (lambda d: d["sweep"]["parameters"].update(seed=[1]), "derived per point"),
        (lambda d: d["sweep"].update(mode="lattice"), "sweep.mode"),
        (lambda d: d["sweep"]["parameters"].update(algorithm=[]), "non-empty list"),
        (lambda d: d["sweep"]["parameters"].update(algorithm=["pid"]), "unknown guidance laws"),
        (lambda d: d["sweep"]["fixed"].update(algorithm="los"), "both varied and fixed"),
        (lambda d: d["sweep"].update(replicates=0), "replicates"),
        (lambda d: d["sweep"]["parameters"].update(current_north=[float("nan")]), "finite"),
        (lambda d: d.update(seed=-1), "seed must be"),
        (lambda d: d.update(colour="red"), "unknown keys"),
        (lambda d: d["sweep"].update(mode="random"), "samples"),
        (lambda d: d["sweep"].update(graph_sample=2), "needs one mission file"),
        (lambda d: d["sweep"].update(graph_speedup=-1), "graph_speedup must be"),
        (lambda d: d.update(kind="batch"), "needs a 'batch'"),
    ],
)
def test_malformed_sweeps_are_refused_with_the_reason(edit, reason, small_sweep):
    d = small_sweep()
    edit(d)
    with pytest.raises(SpecError, match=reason):
        spec_from_dict(d)


def test_batch_jobs_and_unknown_tasks(tmp_path):
    spec = spec_from_dict(
        {"kind": "batch", "batch": {"bags": ["b1", "b2"], "tasks": ["report"]}}, tmp_path
    )
    pts = expand(spec)
    assert [p.params["bag"] for p in pts] == ["b1", "b2"]
    assert pts[0].args["bags"] == [str(tmp_path.resolve() / "b1")]
    (job,) = expand(spec_from_dict({"batch": {"jobs": [{"task": "identify", "bag": "b1"}]}}))
    assert job.task == "identify"
    with pytest.raises(SpecError, match="unknown task"):
        spec_from_dict({"batch": {"jobs": [{"task": "sing", "bag": "b1"}]}})


def test_load_spec_reports_bad_files(tmp_path):
    with pytest.raises(SpecError, match="cannot read"):
        load_spec(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("sweep: [unclosed\n")
    with pytest.raises(SpecError, match="not valid YAML"):
        load_spec(bad)


@pytest.mark.parametrize(
    "path",
    sorted(
        (__import__("pathlib").Path(__file__).parents[3] / "bench" / "campaigns").glob("*.yaml")
    ),
    ids=lambda p: p.name,
)
def test_every_committed_campaign_spec_loads_and_expands(path):
    pts = expand(load_spec(path))
    assert pts and len({p.id for p in pts}) == len(pts)
