"""morvarid identify / resim on a short simulated bag: the hull file and what loads it."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest
import yaml
from morvarid_model.params import resolve_hull

from morvarid_ident import identify, resim, simbag
from morvarid_ident import manoeuvres as mn
from morvarid_ident import scenarios as sc


def morvarid(argv):
    """``morvarid identify|resim ...`` (the CLI hands the rest of argv to these mains)."""
    return {"identify": identify.main, "resim": resim.main}[argv[0]](argv[1:])


@pytest.fixture(scope="module")
def short_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("ident") / "bag"
    m = mn.sequence(mn.speed_steps(levels=(40.0, 100.0), step=25.0), mn.zigzag(cycles=2))
    t, s, c = simbag.record_manoeuvre(m, sc.TRUE_DIAGONAL, env=sc.SEA)
    simbag.write_bag(path, t, s, c, meta=simbag.truth_meta(sc.TRUE_DIAGONAL, sc.THRUSTERS_150N,
                                                           sc.SEA))  # fmt: skip
    return path


def test_identify_writes_a_hull_file_the_sim_and_ekf_load(short_bag, tmp_path, capsys):
    out = tmp_path / "hull.yaml"
    assert morvarid(["identify", str(short_bag), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "identified" in text and f"wrote {out}" in text
    doc = yaml.safe_load(out.read_text())
    assert doc["source"] == "simulated"
    assert out.read_text().startswith("# identified from simulated bags")
    ident = doc["identification"]
    assert set(ident["parameters"]) >= {"m11", "dv", "misalignment", "gain_diff"}
    assert ident["unidentified"]  # a short run leaves the higher orders open
    assert ident["suggested_manoeuvres"]
    hull = resolve_hull(str(out))
    assert hull.m11 == pytest.approx(sc.TRUE_DIAGONAL.m11, rel=0.05)
    from morvarid_ekf.filter import HullEkf

    from morvarid_ekf.config import EkfConfig
    from morvarid_sim.config import SimConfig

    SimConfig(hull=str(out)).validate()
    from morvarid_sim.engine import build_models

    sim, _, _ = build_models(SimConfig(hull=str(out)))
    assert sim.hull == hull  # the simulator's water is the identified hull
    cfg = replace(EkfConfig(), hull=str(out))
    cfg.validate()
    assert HullEkf(cfg).hull == hull
    with pytest.raises(ValueError, match="hull"):
        replace(EkfConfig(), hull=str(tmp_path / "missing.txt")).validate()


def test_resim_with_the_identified_and_the_default_hull(short_bag, tmp_path, capsys):
    out = tmp_path / "hull.yaml"
    assert morvarid(["identify", str(short_bag), "--out", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["hull"]["model"] == "diagonal"
    assert morvarid(["resim", str(short_bag), "--hull", str(out), "--json"]) == 0
    ident = json.loads(capsys.readouterr().out)["divergence"]
    assert morvarid(["resim", str(short_bag), "--json"]) == 0
    default = json.loads(capsys.readouterr().out)["divergence"]
    assert ident["30.0"]["position_m"] < 0.5 < default["30.0"]["position_m"]
    assert morvarid(["resim", str(short_bag)]) == 0
    assert "after    60 s" in capsys.readouterr().out


def test_identify_bad_bag_is_a_clear_error(tmp_path, capsys):
    assert morvarid(["identify", str(tmp_path / "none"), "--out", str(tmp_path / "h.yaml")]) == 1
    assert "morvarid identify:" in capsys.readouterr().err
    assert morvarid(["resim", str(tmp_path / "none")]) == 1


def test_identify_fix_holds_terms_and_carries_their_uncertainty(short_bag, tmp_path, capsys):
    out, free = tmp_path / "held.yaml", tmp_path / "free.yaml"
    assert morvarid(["identify", str(short_bag), "--out", str(out), "--fix", "dv3,dr3"]) == 0
    assert "held at the default hull's values" in capsys.readouterr().out
    doc = yaml.safe_load(out.read_text())
    ident = doc["identification"]
    assert set(ident["held"]) == {"dv3", "dr3"}
    assert not {"dv3", "dr3"} & set(ident["parameters"])
    hull = resolve_hull(str(out))
    from morvarid_model.params import MORVARID

    assert (hull.dv3, hull.dr3) == (MORVARID.dv3, MORVARID.dr3)  # held: the default's
    # held with a 50 % sigma: dr's standard error is larger than with dr3 taken as known
    assert morvarid(["identify", str(short_bag), "--out", str(free), "--fix", "dv3,dr3",
                     "--held-sigma", "0"]) == 0  # fmt: skip
    capsys.readouterr()
    tight = yaml.safe_load(free.read_text())["identification"]["parameters"]["dr"]["se"]
    assert ident["parameters"]["dr"]["se"] > tight > 0
    assert morvarid(["identify", str(short_bag), "--out", str(out), "--fix", "gain_diff"]) == 1
    assert "only hull terms can be fixed" in capsys.readouterr().err
