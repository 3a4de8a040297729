"""The live chain (bathy_node's core) against the batch chain and the known seabed; the
shallow-water alarm (SIMULATED survey)."""

from __future__ import annotations

import numpy as np
import pytest
from morvarid_bathy import georef, live, pipeline, synthetic, vessel
from morvarid_model.sounder import SounderErrors


def _feed(lb, data, t_end=None):
    """Odometry and pings interleaved in time order, as they would arrive."""
    p = data.pose
    vx = np.gradient(p.x, p.t)
    vy = np.gradient(p.y, p.t)
    events = [(t, 0, i, None) for i, t in enumerate(p.t)]
    for name, (st, _) in data.pings.items():
        events += [(t, 1, i, name) for i, t in enumerate(st)]
    out = []
    for t, kind, i, name in sorted(events, key=lambda e: (e[0], e[1])):
        if t_end is not None and t > t_end:
            break
        if kind == 0:
            lb.odometry(p.t[i], p.x[i], p.y[i], p.yaw[i], p.var_x[i], p.var_y[i], p.cov_xy[i],
                        p.var_yaw[i], vx[i], vy[i])  # fmt: skip
        else:
            out.append(lb.sounding(name, t, data.pings[name][1][i]))
    return out


def test_live_soundings_match_the_batch_chain_and_flag_the_spikes():
    v = vessel.load(vessel.default_path())
    survey = synthetic.SyntheticSurvey(sounder=SounderErrors(spike_rate=0.01), seed=4, lines=2)
    data, _ = survey.make(v)
    lb = live.LiveBathy(v)
    got = [s for s in _feed(lb, data) if s is not None]
    batch = pipeline.process(data, v, georef.Geodesy(36.856451, 53.369))
    c = batch.columns
    key = {(v.names[k], round(t, 6)): i for i, (k, t) in
           enumerate(zip(c["sounder_index"], c["ping_time"], strict=True))}  # fmt: skip
    idx = np.array([key[(s.sounder, round(s.t, 6))] for s in got])
    depth = np.array([s.depth for s in got])
    x = np.array([s.x for s in got])
    clean = np.array([s.flag == "" for s in got])
    # the same depth and place as the batch chain (no extrapolation needed here)
    assert np.allclose(depth, c["depth"][idx], atol=1e-9)
    assert np.allclose(x[clean], c["east_map"][idx][clean], atol=0.05)
    assert np.allclose([s.tvu95 for s in got], c["tvu95"][idx], rtol=1e-6)
    # what the batch chain flags the live chain flags too (its median sees only the past)
    flagged = c["flags"][idx] != 0
    assert flagged.sum() >= 5
    assert np.mean(~clean[flagged]) >= 0.9
    assert np.mean(clean[~flagged]) >= 0.99
    assert lb.counters.soundings == len(got) and lb.counters.clean == clean.sum()
    g = lb.grid_values()
    assert (g >= 0).sum() > 10 and g.max() <= 100
    assert lb.status()[0] == 0 and not lb.alarm


def test_shallow_water_alarm_raises_and_clears_with_hysteresis():
    v = vessel.load(vessel.default_path())

    def ramp(x, y):  # 6 m shoaling to 1 m at 100 m East, then deep again past 130 m
        x = np.asarray(x, float)
        return np.where(x < 130.0, np.maximum(6.0 - 0.05 * x, 1.0), 6.0) + 0.0 * np.asarray(y)

    survey = synthetic.SyntheticSurvey(seabed=ramp, lines=1, seed=2)
    data, _ = survey.make(v)
    cfg = live.LiveConfig(min_ukc=1.5, keel_draft=0.35, alarm_margin=0.0)
    lb = live.LiveBathy(v, cfg)
    got = [s for s in _feed(lb, data) if s is not None and s.flag == ""]
    first = next(s for s in got if s.ukc < 1.5)
    raised = [s for s in got if s.ukc < 1.5][cfg.alarm_count - 1]
    assert lb.counters.alarms == 1
    assert raised.x == pytest.approx(first.x, abs=1.0)
    # the depth that raised it: UKC 1.5 m at 1.85 m below the surface, 83 m East
    assert 80.0 < raised.x < 86.0
    assert not lb.alarm  # cleared in the deep water past 130 m
    lb2 = live.LiveBathy(v, cfg)
    _feed(lb2, data, t_end=110.0)  # stop at 1 m of water: still raised
    assert lb2.alarm
    level, msg, values = lb2.status()
    assert level == 2 and "SHALLOW WATER" in msg and values["alarms"] == 1


def test_the_alarm_margin_raises_it_before_the_clearance_reaches_min_ukc():
    v = vessel.load(vessel.default_path())

    def ramp(x, y):
        return np.maximum(6.0 - 0.05 * np.asarray(x, float), 1.0) + 0.0 * np.asarray(y)

    data, _ = synthetic.SyntheticSurvey(seabed=ramp, lines=1, seed=2).make(v)
    cfg = live.LiveConfig(min_ukc=1.0, keel_draft=0.35, alarm_margin=0.5)
    lb = live.LiveBathy(v, cfg)
    got = [s for s in _feed(lb, data) if s is not None and s.flag == ""]
    raised = [s for s in got if s.ukc < 1.5][cfg.alarm_count - 1]
    assert lb.counters.alarms == 1
    assert raised.ukc >= 1.0 + 0.5 - 0.2  # at min_ukc + margin (noise), not at min_ukc
    assert 80.0 < raised.x < 86.0  # UKC 1.5 m, as min_ukc 1.5 without a margin
    assert lb.status()[2]["alarm_ukc_m"] == 1.5
    lb0 = live.LiveBathy(v, live.LiveConfig(min_ukc=1.0, keel_draft=0.35, alarm_margin=0.0))
    got0 = [s for s in _feed(lb0, data) if s is not None and s.flag == ""]
    late = [s for s in got0 if s.ukc < 1.0][cfg.alarm_count - 1]
    assert late.x > raised.x + 8.0  # 0.5 m of margin on a 5 % slope: 10 m earlier


def test_bad_input_is_counted_not_a_crash():
    v = vessel.load(vessel.default_path())
    lb = live.LiveBathy(v)
    assert lb.sounding("center", 1.0, 5.0).flag == "no_pose"
    assert lb.sounding("nosuch", 1.0, 5.0) is None
    assert lb.sounding("center", 1.0, float("nan")) is None
    assert not lb.odometry(1.0, float("nan"), 0, 0, 1, 1, 0, 0.01, 0, 0)
    assert lb.counters.bad_input == 3
    assert lb.status()[0] == 1
    with pytest.raises(ValueError):
        live.LiveConfig(grid_cells=1).validate()
