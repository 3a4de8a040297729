"""Flags with reasons, never deletion."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from morvarid_bathy import georef, pipeline, qc, synthetic, vessel


@pytest.fixture(scope="module")
def sim_vessel():
    # the file's sounder latency (the simulator's 50 ms) off: these tests give ping times
    v = vessel.load(vessel.default_path())
    return dataclasses.replace(
        v, transducers=tuple(dataclasses.replace(t, latency=0.0) for t in v.transducers)
    )


@pytest.fixture(scope="module")
def geo():
    return georef.Geodesy(36.856451, 53.369)


def _survey(sim_vessel, **kw):
    data, truth = synthetic.SyntheticSurvey(lines=1, seed=5, **kw).make(sim_vessel)
    return data, truth


def test_clean_synthetic_survey_is_not_flagged(sim_vessel, geo):
    data, _ = _survey(sim_vessel)
    s = pipeline.process(data, sim_vessel, geo)
    assert np.mean(s.clean) > 0.995


def test_spike_double_echo_range_and_disagreement_are_flagged_with_their_reason(sim_vessel, geo):
    data, _ = _survey(sim_vessel)
    t, d = data.pings["center"]
    d = d.copy()
    d[100] += 1.0  # a spike
    d[200] = 2 * (d[200] - 0.3) + 0.3  # the second bottom echo
    d[300] = 0.35  # 5 cm below the transducer: the range gate
    data.pings["center"] = (t, d)
    tp, dp = data.pings["port"]
    dp = dp.copy()
    dp[400] += 0.5  # disagrees with centre and starboard at its epoch
    data.pings["port"] = (tp, dp)
    s = pipeline.process(data, sim_vessel, geo)
    c = s.columns
    n_pings = sum(len(v[0]) for v in data.pings.values())
    assert len(s) == n_pings, "flagged soundings stay in the output"
    why = qc.reasons(c["flags"])

    def row(name, i):
        k = sim_vessel.names.index(name)
        return np.flatnonzero(c["sounder_index"] == k)[i]

    assert "spike" in why[row("center", 100)]
    assert "double_echo" in why[row("center", 200)]
    assert "range" in why[row("center", 300)]
    assert "spike" in why[row("port", 400)] or "disagree" in why[row("port", 400)]
    assert "disagree" in why[row("port", 400)]
    # the neighbours of the bad port sounding are not blamed for it
    assert not c["flags"][row("center", 400)] & qc.FLAGS["disagree"]
    assert not c["flags"][row("stbd", 400)] & qc.FLAGS["disagree"]


def test_a_steep_across_track_slope_is_not_disagreement(sim_vessel, geo):
    def slope(x, y):  # 20 % deeper to the South: 0.24 m across the 1.2 m of transducers
        return 8.0 - 0.2 * np.asarray(y) + 0.0 * np.asarray(x)

    data, _ = _survey(sim_vessel, seabed=slope)
    s = pipeline.process(data, sim_vessel, geo)
    assert np.count_nonzero(s.columns["flags"] & qc.FLAGS["disagree"]) <= 0.005 * len(s)


def test_poor_pose_covariance_and_stale_gnss_are_flagged(sim_vessel, geo):
    data, _ = _survey(sim_vessel)
    p = data.pose
    p.var_x = p.var_x.copy()
    p.var_x[(p.t > 20) & (p.t < 40)] = 9.0  # 3 m sigma
    data.fixes = (np.arange(0.0, 60.0, 0.2), np.zeros(300))  # fixes stop at 60 s
    s = pipeline.process(data, sim_vessel, geo)
    c = s.columns
    mid = (c["ping_time"] > 21) & (c["ping_time"] < 39)
    assert np.all(c["flags"][mid] & qc.FLAGS["pose_cov"])
    late = c["ping_time"] > 63
    assert np.all(c["flags"][late] & qc.FLAGS["gnss"])
    assert not np.any(c["flags"][c["ping_time"] < 19] & (qc.FLAGS["gnss"] | qc.FLAGS["pose_cov"]))


def test_qc_config_validation():
    with pytest.raises(ValueError):
        qc.QcConfig(window=4).validate()
    with pytest.raises(ValueError):
        qc.QcConfig(double_echo_band=(0.9, 2.0)).validate()
