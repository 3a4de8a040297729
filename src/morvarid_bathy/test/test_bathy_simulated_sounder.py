"""The chain against the simulator's own seabed and sounder error model (SIMULATED):
morvarid_sim's default seabed (shelf, relief, the two bumps) and its sounders
(morvarid_model.sounder: footprint, a + b d noise, 50 ms latency, spikes, double
echoes, dropouts), with the shipped vessel file (its budget matched to the simulator).
Two tie lines cross the three main lines."""

from __future__ import annotations

import numpy as np
import pytest
from morvarid_bathy import cube, georef, lines, pipeline, s44, synthetic, vessel
from morvarid_bathy import grid as gridmod
from morvarid_model.seabed import ShelfParams, ShelfSeabed

from morvarid_sim.config import SimConfig, parse_bumps


@pytest.fixture(scope="module")
def run():
    c = SimConfig()
    seabed = ShelfSeabed(ShelfParams(
        depth0=c.seabed_depth0, slope_north=c.seabed_slope_north,
        relief_amplitude=c.seabed_relief, seed=c.seabed_seed,
        bumps=parse_bumps(c.seabed_bumps),
    ))  # fmt: skip
    v = vessel.load(vessel.default_path())
    survey = synthetic.SyntheticSurvey(seabed=seabed.depth, sounder=c.sounder_errors(), seed=5,
                                       cross_lines=2)  # fmt: skip
    data, truth = survey.make(v)
    s = pipeline.process(data, v, georef.Geodesy(36.856451, 53.369))
    # the truth in the soundings' order (ping time, then sounder)
    k = np.concatenate([np.full(len(truth[n]["t"]), i) for i, n in enumerate(v.names)])
    t = np.concatenate([truth[n]["t"] for n in v.names])
    o = np.lexsort((k, t))
    assert np.allclose(s.columns["ping_time"], t[o])
    tr = {key: np.concatenate([truth[n][key] for n in v.names])[o]
          for key in ("x", "y", "depth", "event")}  # fmt: skip
    return s, tr, seabed


def test_spikes_and_double_echoes_are_flagged_and_little_else(run):
    s, tr, _ = run
    flagged = s.columns["flags"] != 0
    for ev in ("spike", "double_echo"):
        m = tr["event"] == ev
        assert m.sum() >= 10, ev  # the error model made some
        assert flagged[m].all(), ev
    ok = tr["event"] == "ok"
    assert flagged[ok].mean() < 0.01


def test_reported_tvu_is_calibrated_and_thu_holds_the_errors(run):
    s, tr, _ = run
    c = s.columns
    ok = s.clean
    dz = c["depth"][ok] - tr["depth"][ok]
    assert abs(dz.mean()) <= 0.01
    share_tvu = np.mean(np.abs(dz) <= c["tvu95"][ok])
    assert 0.93 <= share_tvu <= 0.97, share_tvu
    assert np.mean(np.abs(dz) <= s44.order("Special").tvu(c["depth"][ok])) >= 0.95
    dh = np.hypot(c["east_map"][ok] - tr["x"][ok], c["north_map"][ok] - tr["y"][ok])
    share_thu = np.mean(dh <= c["thu95"][ok])
    # the placed nadir against the true transducer: the pose error (a 5 s Gauss-Markov
    # walk drawn at the covariance handed to the chain) is all of it; one survey holds
    # about 100 independent pose errors, so its share scatters by +-2 %: the 93-97 %
    # calibration is shown over 20 surveys (test_bathy_end_to_end)
    assert 0.91 <= share_thu <= 0.99, share_thu
    print(f"TVU share {share_tvu:.3f}, THU share {share_thu:.3f}")


def test_grid_nodes_and_cube_uncertainty_against_the_seabed(run):
    s, _, seabed = run
    c = s.columns
    ok = s.clean
    x, y, z, tvu, thu = (c[k][ok] for k in ("east_map", "north_map", "depth", "tvu95", "thu95"))
    spec = gridmod.GridSpec.covering(x, y, 2.0)
    xs, ys = spec.node_centres()
    truth = seabed.depth(*np.meshgrid(xs, ys))
    g = gridmod.weighted_grid(x, y, z, tvu, spec)
    m = g.count >= 5
    err = (g.depth - truth)[m]
    special = np.mean(np.abs(err) <= s44.order("Special").tvu(g.depth[m]))
    print(f"nodes with >= 5 soundings: {m.sum()}, {special:.3f} within Special Order TVU")
    assert special >= 0.95
    cg, _ = cube.cube_grid(x, y, z, tvu, thu, spec)
    m = cg.count >= 1
    inside = np.mean(np.abs(cg.depth - truth)[m] <= cg.uncertainty[m])
    assert 0.93 <= inside <= 0.97, inside
    print(f"CUBE nodes inside their 95 % uncertainty {inside:.3f} ({m.sum()} nodes)")


def test_default_resolution_and_cross_line_differences(run):
    s, _, _ = run
    c = s.columns
    ok = s.clean
    trk = tuple(c[k][ok] for k in ("ping_time", "east_map", "north_map", "yaw_deg"))
    res = lines.default_resolution(*trk, c["sounder_index"][ok], footprint_diameter=0.8)
    assert res["line_spacing_m"] == pytest.approx(25.0, abs=1.0)
    assert res["ping_spacing_m"] == pytest.approx(1.1 / 5.0, abs=0.03)
    assert res["resolution_m"] == 2.0
    x = lines.crossings(*trk, c["depth"][ok], c["tvu95"][ok])
    assert x["main_lines"] == 3 and x["cross_lines"] == 2
    assert len(x["crossings"]) == 6 and x["soundings"] > 100
    assert abs(x["mean_m"]) < 0.01
    assert x["share_within_sqrt2_tvu_1a"] >= 0.95
    assert x["share_within_own_tvu"] >= 0.95
    print({k: v for k, v in x.items() if k != "crossings"})


def test_nice_resolutions():
    assert [lines.nice_up(v) for v in (0.3, 1.1, 2.0, 2.2, 4.0, 7.0, 12.0)] == [
        0.5, 2.0, 2.0, 2.5, 5.0, 10.0, 20.0]  # fmt: skip
