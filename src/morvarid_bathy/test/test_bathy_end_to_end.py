"""End to end on a SIMULATED survey (synthetic.py) with injected errors: 150 ms latency,
a 5 cm draft error on one transducer, a 5 m/s sound-speed error. Uncorrected they show;
with the vessel file and the sound-speed profile saying the truth, the chain removes
them. (Estimating them from the data, the calibration step, is a later part of issue
14: here the corrections are given.)"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from morvarid_bathy import georef, pipeline, s44, soundspeed, synthetic, vessel

DATUM = (36.856451, 53.369, 0.0)
LATENCY = 0.15
DRAFT_BIAS = 0.05  # the port transducer sits 5 cm deeper than the vessel file says
WATER_C = 1495.0  # the sounders are set to 1500 m/s


@pytest.fixture(scope="module")
def case():
    v = vessel.load(vessel.default_path())
    survey = synthetic.SyntheticSurvey(
        seed=3,
        latency={name: LATENCY for name in v.names},
        draft_bias={"port": DRAFT_BIAS},
        water_sound_speed=WATER_C,
        position_sigma=0.0,  # the pose is the truth: the along-track check sees the latency only
    )
    data, truth = survey.make(v)
    return v, data, truth, georef.Geodesy(*DATUM)


def _errors(s, v, truth):
    c = s.columns
    out = {}
    for k, name in enumerate(v.names):
        m = c["sounder_index"] == k
        tr = truth[name]
        out[name] = {
            "dz": c["depth"][m] - tr["depth"],
            "along": (c["east_map"][m] - tr["x"]) * np.cos(np.radians(c["yaw_deg"][m]))
            + (c["north_map"][m] - tr["y"]) * np.sin(np.radians(c["yaw_deg"][m])),
            "tvu": c["tvu95"][m],
            "depth": c["depth"][m],
        }
    return out


def test_uncorrected_the_injected_errors_show(case):
    v, data, truth, geo = case
    s = pipeline.process(data, v, geo)
    e = _errors(s, v, truth)
    # 5 m/s too slow a water: depths 5/1500 too deep (2 cm at 6 m), port 5 cm more
    below = truth["center"]["depth"] - 0.3
    assert np.mean(e["center"]["dz"]) == pytest.approx(
        np.mean(below) * (1500 / WATER_C - 1), abs=0.003
    )
    assert np.mean(e["center"]["dz"]) > 0.015
    assert np.mean(e["port"]["dz"]) - np.mean(e["center"]["dz"]) == pytest.approx(
        -DRAFT_BIAS, abs=0.005
    )
    # 150 ms late stamps, the file says 50 ms: at 1.1 m/s the soundings lie 0.11 m ahead
    late = LATENCY - v.transducer("center").latency
    assert late == pytest.approx(0.1)
    assert np.mean(e["center"]["along"]) == pytest.approx(1.1 * late, abs=0.03)


def test_corrected_soundings_are_unbiased_and_within_special_order(case, tmp_path):
    v, data, truth, geo = case
    prof = tmp_path / "cast.csv"
    prof.write_text(f"depth_m,sound_speed_mps\n0,{WATER_C}\n50,{WATER_C}\n")
    trs = []
    for t in v.transducers:
        t = dataclasses.replace(t, latency=LATENCY)
        if t.name == "port":
            t = dataclasses.replace(
                t,
                draft=t.draft + DRAFT_BIAS,
                lever_arm=(*t.lever_arm[:2], t.lever_arm[2] - DRAFT_BIAS),
            )
        trs.append(t)
    ss = dataclasses.replace(v.sound_speed, source="profile", profile_file=str(prof))
    vc = dataclasses.replace(v, transducers=tuple(trs), sound_speed=ss)
    vc.validate()
    s = pipeline.process(data, vc, geo)
    e = _errors(s, vc, truth)
    dz = np.concatenate([e[n]["dz"] for n in vc.names])
    depth = np.concatenate([e[n]["depth"] for n in vc.names])
    tvu = np.concatenate([e[n]["tvu"] for n in vc.names])
    assert s.clean.mean() > 0.99
    assert abs(dz.mean()) <= 0.01  # sounding bias <= 1 cm
    for name in vc.names:
        assert abs(e[name]["dz"].mean()) <= 0.01, name
        assert abs(np.mean(e[name]["along"])) < 0.03, name
    special = np.mean(np.abs(dz) <= s44.order("Special").tvu(depth))
    print(f"corrected: bias {100 * dz.mean():+.2f} cm, within Special Order TVU {special:.3f}, "
          f"inside their own TVU {np.mean(np.abs(dz) <= tvu):.3f}")  # fmt: skip
    assert special >= 0.95
    assert 0.93 <= np.mean(np.abs(dz) <= tvu) <= 0.97  # TVU calibrated (THU: the test below)
    # the profile's harmonic mean is the constant speed of the cast
    assert np.allclose(s.columns["sound_speed_mean"], WATER_C)
    assert soundspeed.SoundSpeedProfile.read_csv(prof).speed_at(3.0) == WATER_C


def test_thu_holds_95_percent_of_the_placement_errors_over_20_surveys():
    """THU against the true transducer position: the pose handed to the chain errs by a
    Gauss-Markov walk drawn at its own covariance (0.3 m per axis), so 2.45 sigma of the
    summed covariance must hold 93-97 % of the horizontal errors. 20 surveys of about
    100 independent pose errors each (a single one scatters by +-2 %)."""
    v = vessel.load(vessel.default_path())
    geo = georef.Geodesy(*DATUM)
    inside, shares = 0, []
    total = 0
    for seed in range(1, 21):
        data, truth = synthetic.SyntheticSurvey(seed=seed, position_sigma=0.3).make(v)
        s = pipeline.process(data, v, geo)
        c = s.columns
        k = np.concatenate([np.full(len(truth[n]["t"]), i) for i, n in enumerate(v.names)])
        o = np.lexsort((k, np.concatenate([truth[n]["t"] for n in v.names])))
        tx = np.concatenate([truth[n]["x"] for n in v.names])[o]
        ty = np.concatenate([truth[n]["y"] for n in v.names])[o]
        ok = s.clean
        dh = np.hypot(c["east_map"][ok] - tx[ok], c["north_map"][ok] - ty[ok])
        hit = dh <= c["thu95"][ok]
        inside += int(hit.sum())
        total += int(ok.sum())
        shares.append(hit.mean())
    share = inside / total
    print(f"THU share over 20 surveys {share:.4f} (per survey {min(shares):.3f}-{max(shares):.3f})")
    assert 0.93 <= share <= 0.97, share
