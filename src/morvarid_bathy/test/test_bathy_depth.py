"""Depth and vertical chain signs: DPT offset, draft once, sound speed, squat, heave,
water level."""

from __future__ import annotations

import dataclasses
import math

import gsw
import numpy as np
import pytest
from morvarid_bathy import georef, pipeline, qc, soundspeed, vertical, vessel

DATUM = (36.856451, 53.369, 0.0)


@pytest.fixture(scope="module")
def sim_vessel():
    # the file's sounder latency (the simulator's 50 ms) off: these tests give ping times
    v = vessel.load(vessel.default_path())
    return dataclasses.replace(
        v, transducers=tuple(dataclasses.replace(t, latency=0.0) for t in v.transducers)
    )


@pytest.fixture(scope="module")
def geo():
    return georef.Geodesy(*DATUM)


def _run(v, geo, published, *, water_level=None, heave=None, temp=None, profile=None, speed=0.0):
    n = 100
    t = np.arange(n) * 0.1
    pose = georef.PoseSeries(t=t, x=np.zeros(n), y=np.zeros(n), yaw=np.zeros(n),
                             speed=np.full(n, speed))  # fmt: skip
    stamps = np.arange(len(published)) * 0.2 + 1.0
    data = pipeline.SurveyData(
        pings={"center": (stamps, np.asarray(published, float))}, pose=pose, heave=heave,
        temperature=temp,
    )  # fmt: skip
    return pipeline.process(data, v, geo, water_level=water_level, profile=profile).columns


def test_dpt_offset_sign_follows_nmea():
    assert vertical.nmea_depth("DPT", 5.0, 0.3) == {"below_transducer": 5.0, "below_surface": 5.3}
    assert vertical.nmea_depth("DPT", 5.0, -0.5) == {"below_transducer": 5.0, "below_keel": 4.5}
    assert vertical.nmea_depth("DBT", 5.0) == {"below_transducer": 5.0}
    with pytest.raises(ValueError):
        vertical.nmea_depth("DPT", -1.0, 0.3)


def test_draft_is_applied_once_whatever_the_driver_added(sim_vessel, geo):
    # the driver added its 0.3 m offset (published = below transducer + 0.3)
    c = _run(sim_vessel, geo, [5.3, 5.3, 5.3])
    assert c["raw_below_transducer"] == pytest.approx([5.0] * 3)
    assert c["depth_below_surface"] == pytest.approx([5.3] * 3)
    # a driver that added nothing: the vessel file says so, same depth below the surface
    tr = [dataclasses.replace(t, published_offset=0.0) for t in sim_vessel.transducers]
    v0 = dataclasses.replace(sim_vessel, transducers=tuple(tr))
    c0 = _run(v0, geo, [5.0, 5.0, 5.0])
    assert c0["depth_below_surface"] == pytest.approx([5.3] * 3)


def test_sound_speed_ratio_from_mtw_and_salinity_teos10(sim_vessel, geo):
    ss = dataclasses.replace(sim_vessel.sound_speed, source="mtw", salinity_psu=12.8)
    v = dataclasses.replace(sim_vessel, sound_speed=ss)
    temp = (np.array([0.0, 20.0]), np.array([18.0, 18.0]), np.array([0.04, 0.04]))
    c = _run(v, geo, [10.3], temp=temp)
    raw = 10.0
    p = gsw.p_from_z(-(raw + 0.3) / 2, DATUM[0])
    sa = gsw.SA_from_SP(12.8, p, DATUM[1], DATUM[0])
    c_true = float(gsw.sound_speed(sa, gsw.CT_from_t(sa, 18.0, p), p))
    assert 1470 < c_true < 1500  # brackish, 18 C
    assert c["sound_speed_mean"][0] == pytest.approx(c_true, abs=1e-6)
    assert c["below_transducer"][0] == pytest.approx(raw * c_true / 1500.0, abs=1e-9)
    assert c["sound_speed_correction"][0] == pytest.approx(raw * (c_true / 1500.0 - 1))
    # without any MTW the sounding is flagged, not corrected with a guess
    c2 = _run(v, geo, [10.3])
    assert c2["flags"][0] & qc.FLAGS["no_sound_speed"]
    assert c2["below_transducer"][0] == pytest.approx(raw)


def test_sound_speed_profile_harmonic_mean():
    # two layers: 1450 m/s to 5 m, 1550 m/s below (piecewise linear between samples)
    prof = soundspeed.SoundSpeedProfile(np.array([0.0, 5.0, 5.001, 50.0]),
                                        np.array([1450.0, 1450.0, 1550.0, 1550.0]))  # fmt: skip
    # a true depth of 10 m below a transducer at 0 m: one-way time 5/1450 + 5/1550 (+ tiny)
    tau = 5.0 / 1450 + 4.999 / 1550 + 0.001 * math.log(1550 / 1450) / 100.0
    raw = tau * 1500.0
    below, c_mean = prof.depth_from_raw(np.array([raw]), 1500.0, 0.0)
    assert below[0] == pytest.approx(10.0, abs=1e-6)
    assert c_mean[0] == pytest.approx(10.0 / tau, rel=1e-9)
    # a uniform profile is the plain ratio
    uni = soundspeed.SoundSpeedProfile(np.array([0.0, 100.0]), np.array([1480.0, 1480.0]))
    below, _ = uni.depth_from_raw(np.array([10.0]), 1500.0, 0.3)
    assert below[0] == pytest.approx(10.0 * 1480 / 1500, abs=1e-9)


def test_water_level_reduction_sign(sim_vessel, geo):
    # the water stands 0.5 m above the chart datum: the charted depth is 0.5 m less
    c = _run(sim_vessel, geo, [5.3], water_level=vertical.WaterLevel(0.5))
    assert c["depth_below_surface"][0] == pytest.approx(5.3)
    assert c["depth"][0] == pytest.approx(4.8)
    # a gauge series: interpolated, and never extrapolated
    gauge = vertical.WaterLevel(t=[0.0, 2.0], level=[0.0, 1.0], source="gauge")
    c = _run(sim_vessel, geo, [5.3, 5.3, 5.3, 5.3, 5.3, 5.3], water_level=gauge)
    assert c["water_level"][0] == pytest.approx(0.5)  # ping at 1.0 s
    assert c["depth"][0] == pytest.approx(4.8)
    late = c["ping_time"] > 2.0
    assert np.all(np.isnan(c["depth"][late]))
    assert np.all(c["flags"][late] & qc.FLAGS["no_water_level"])


def test_gauge_csv(tmp_path):
    p = tmp_path / "gauge.csv"
    p.write_text("# tide gauge\ntime_s,level_m\n0,0.1\n10,0.3\n")
    wl = vertical.WaterLevel.read_csv(p)
    assert wl.at(np.array([5.0]))[0] == pytest.approx(0.2)
    p.write_text("t,h\n0,1\n")
    with pytest.raises(vertical.WaterLevelError):
        vertical.WaterLevel.read_csv(p)


def test_squat_heave_and_induced_heave_signs(sim_vessel, geo):
    v = dataclasses.replace(sim_vessel, squat_speeds=(0.0, 2.0), squat_values=(0.0, 0.1))
    c = _run(v, geo, [5.3], speed=1.0)
    assert c["squat"][0] == pytest.approx(0.05)
    assert c["depth_below_surface"][0] == pytest.approx(5.35)  # sinkage puts it deeper
    # the boat heaved up 0.2 m: the transducer is 0.2 m nearer the surface than its draft
    heave = (np.array([0.0, 20.0]), np.array([0.2, 0.2]))
    c = _run(sim_vessel, geo, [5.3], heave=heave)
    assert c["depth_below_surface"][0] == pytest.approx(5.1)
    # positive roll (starboard down) lifts the port transducer (lever y +0.6, z -0.3)
    lz = -0.3
    rz = 0.6 * math.sin(math.radians(10)) + lz * math.cos(math.radians(10))
    assert vertical.induced_heave(lz, rz) == pytest.approx(lz - rz)
    assert vertical.induced_heave(lz, rz) < 0  # shallower
