"""Issue 18's claims on simulated bags of known hulls (slow: whole manoeuvres and fits).

The same cases as bench/bench_ident.py (morvarid_ident.scenarios): true hulls 10-30 %
off the defaults, a 5 N / 3 N m sea the model does not have.
"""

from __future__ import annotations

import math

import pytest
import yaml
from morvarid_ident.data import read_bag
from morvarid_ident.fit import Spec, output_error
from morvarid_ident.identify import result_dict
from morvarid_ident.outage import outage_error
from morvarid_ident.resim import divergence, resim
from morvarid_model.params import MORVARID, MORVARID_COUPLED

from morvarid_ident import scenarios as sc

pytestmark = pytest.mark.slow


def _bag(tmp_path_factory, kind, hull):
    path = tmp_path_factory.mktemp(kind) / "bag"
    sc.write(path, kind, hull)
    return read_bag(path)


@pytest.fixture(scope="module")
def diagonal_fit(tmp_path_factory):
    return output_error(Spec(), [_bag(tmp_path_factory, "excitation", sc.TRUE_DIAGONAL)])


@pytest.fixture(scope="module")
def coupled_fit(tmp_path_factory):
    bag = _bag(tmp_path_factory, "excitation", sc.TRUE_COUPLED)
    return output_error(Spec(model="coupled", base=MORVARID_COUPLED), [bag])


def _check_recovered(res, truth):
    hull_ids = [n for n, ok in zip(res.names, res.identified, strict=True)
                if ok and getattr(truth, n, 0.0)]  # fmt: skip
    assert len(hull_ids) >= 6
    for n in hull_ids:
        v, t, se = res.value(n), getattr(truth, n), res.se[res.names.index(n)]
        assert abs(v - t) <= 0.05 * abs(t), n
        assert abs(v - t) <= 2.0 * se, n
    return hull_ids


def test_excitation_identifies_the_diagonal_hull_30_percent_off(diagonal_fit):
    ids = _check_recovered(diagonal_fit, sc.TRUE_DIAGONAL)
    assert {"m11", "m22", "m33", "du", "dv", "dr"} <= set(ids)
    assert set(diagonal_fit.unidentified) >= {"dv3", "dr3"}  # the report names them
    assert diagonal_fit.suggestions()


def test_excitation_identifies_the_coupled_hull(coupled_fit):
    ids = _check_recovered(coupled_fit, sc.TRUE_COUPLED)
    assert {"m11", "m22", "m33", "drv"} <= set(ids)


def test_a_pivot_turn_and_held_higher_orders_identify_the_coupled_sway_yaw_damping(
    tmp_path_factory, coupled_fit
):
    """dv, dr, dvr: the plain excitation leaves them open (dv2..dr3 take their share);
    with circles at a second speed, a pivot turn and dv2, dv3, dr2, dr3 held at the
    defaults (10-30 % off the truth, their sigma carried), the data pin them."""
    assert {"dv", "dr", "dvr"} <= set(coupled_fit.unidentified)
    bag = _bag(tmp_path_factory, "coupled_excitation", sc.TRUE_COUPLED)
    held = ("dv2", "dv3", "dr2", "dr3")
    res = output_error(Spec(model="coupled", base=MORVARID_COUPLED, fixed=held), [bag])
    ids = _check_recovered(res, sc.TRUE_COUPLED)
    assert {"m11", "m22", "m33", "dv", "dr", "dvr", "drv"} <= set(ids)
    assert not set(held) & set(res.names)


def test_a_plain_survey_cannot_identify_the_damping_the_excitation_can(
    tmp_path_factory, diagonal_fit
):
    survey = output_error(Spec(), [_bag(tmp_path_factory, "survey", sc.TRUE_DIAGONAL)])
    assert {"du", "dv", "dr"} <= set(survey.unidentified)
    assert any("zig-zag" in s for s in survey.suggestions())
    assert {"du", "dv", "dr"}.isdisjoint(diagonal_fit.unidentified)


def test_misalignment_and_cross_current_from_a_survey(tmp_path_factory):
    bag = _bag(tmp_path_factory, "misaligned_survey", sc.TRUE_DIAGONAL)
    res = output_error(Spec(current=True), [bag])
    assert abs(math.degrees(res.misalignment) - 2.0) < 0.3
    ce, cn = res.current
    assert math.hypot(ce, cn + 0.15) < 0.03


@pytest.mark.parametrize("case", ["diagonal", "coupled"])
def test_resim_and_gnss_outage_with_the_identified_hull(
    case, tmp_path_factory, tmp_path, diagonal_fit, coupled_fit
):
    true, res = (sc.TRUE_DIAGONAL, diagonal_fit) if case == "diagonal" else (
        sc.TRUE_COUPLED, coupled_fit)  # fmt: skip
    if case == "coupled":  # the stable hull replays the sea's bag with its whole file
        val = _bag(tmp_path_factory, "validation", true)
        d_id = divergence(val, resim(val, res.hull, res.misalignment, res.gains))
    else:
        # the diagonal hull is directionally unstable: in the sea (forces no bag records)
        # even the true hull leaves the track by 3-16 m in 60 s open loop, and in calm
        # water the file's thruster errors (-0.05 deg, 0.13 %, biased by the sea) take it
        # 10 m off; what is checked is eq 5's identified parameters in calm water
        val = _bag(tmp_path_factory, "calm_validation", true)
        d_id = divergence(val, resim(val, res.hull))
    d_def = divergence(val, resim(val, MORVARID))
    assert d_def[60.0]["position_m"] > 5 * d_id[60.0]["position_m"]
    assert d_id[60.0]["position_m"] < 2.0
    f = tmp_path / "hull.yaml"
    f.write_text(yaml.safe_dump(result_dict(res, ["test"], True)))
    e_id = outage_error(true, str(f), sc.validation())
    e_def = outage_error(true, "morvarid", sc.validation())
    assert e_def >= 2.0 * e_id


def test_the_planners_excitation_missions_identify_what_the_survey_did_not(
    tmp_path_factory,
):
    bags = [_bag(tmp_path_factory, k, sc.TRUE_DIAGONAL)
            for k in ("survey", "zigzag_mission", "circles_mission")]  # fmt: skip
    res = output_error(Spec(), bags)
    assert {"du", "dr"}.isdisjoint(res.unidentified)  # the survey alone: both unidentified
    for n in ("m11", "m22", "m33", "du", "dr"):
        assert res.value(n) == pytest.approx(getattr(sc.TRUE_DIAGONAL, n), rel=0.05)
