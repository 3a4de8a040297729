"""Georeferencing signs: heading sweep, yaw unwrapping, pose gaps, UTM of the datum zone."""

from __future__ import annotations

import math

import numpy as np
import pytest
from morvarid_bathy import georef, pipeline, qc, vessel
from pyproj import Geod

DATUM = (36.856451, 53.369, 0.0)


@pytest.fixture(scope="module")
def sim_vessel():
    return vessel.load(vessel.default_path())


@pytest.fixture(scope="module")
def geo():
    return georef.Geodesy(*DATUM)


def _pose_const(yaw, x=10.0, y=20.0, n=50):
    t = np.arange(n) * 0.1
    return georef.PoseSeries(t=t, x=np.full(n, x), y=np.full(n, y), yaw=np.full(n, yaw))


def test_facing_east_the_starboard_transducer_lies_south_of_the_antenna(sim_vessel):
    stbd = sim_vessel.transducer("stbd")
    pose = _pose_const(0.0).at(np.array([1.0]))
    x, y, _ = georef.transducer_positions(pose, stbd.lever_arm, sim_vessel.reference_lever_arm())
    assert x[0] == pytest.approx(10.0, abs=1e-12)
    assert y[0] == pytest.approx(20.0 - 0.6, abs=1e-12)


@pytest.mark.parametrize("heading_deg", range(0, 360, 15))
def test_starboard_is_to_the_right_and_port_to_the_left_over_a_full_heading_sweep(
    sim_vessel, heading_deg
):
    yaw = math.radians(heading_deg)  # ENU yaw: 0 East, CCW +
    pose = _pose_const(yaw).at(np.array([2.0]))
    fwd = np.array([math.cos(yaw), math.sin(yaw)])
    ref = sim_vessel.reference_lever_arm()
    for name, side in (("stbd", -1.0), ("port", 1.0)):
        x, y, _ = georef.transducer_positions(pose, sim_vessel.transducer(name).lever_arm, ref)
        off = np.array([x[0] - 10.0, y[0] - 20.0])
        cross = fwd[0] * off[1] - fwd[1] * off[0]  # + = to the left of the heading
        assert cross == pytest.approx(side * 0.6, abs=1e-9)
        assert float(np.dot(fwd, off)) == pytest.approx(0.0, abs=1e-9)
    # compass words at the four cardinal headings
    x, y, _ = georef.transducer_positions(pose, sim_vessel.transducer("stbd").lever_arm, ref)
    if heading_deg == 90:  # facing North: starboard is East
        assert x[0] > 10.5
    if heading_deg == 180:  # facing West: starboard is North
        assert y[0] > 20.5
    if heading_deg == 270:  # facing South: starboard is West
        assert x[0] < 9.5


def test_lever_arm_is_taken_relative_to_the_point_the_odometry_gives():
    pose = _pose_const(0.0).at(np.array([1.0]))
    x, y, _ = georef.transducer_positions(pose, (1.0, -0.5, -0.3), (2.0, 0.0, 1.5))
    assert (x[0], y[0]) == pytest.approx((9.0, 19.5))


def test_pitch_and_roll_follow_rep103():
    # positive pitch = nose down: a forward lever arm goes down
    v = georef.rotate((1.0, 0.0, 0.0), np.array([0.0]), math.radians(10), 0.0)
    assert v[0, 2] < 0
    # positive roll = starboard down: a port (y +) lever arm goes up
    v = georef.rotate((0.0, 1.0, 0.0), np.array([0.0]), 0.0, math.radians(10))
    assert v[0, 2] > 0


def test_yaw_interpolation_unwraps_across_pi():
    t = np.array([0.0, 1.0])
    p = georef.PoseSeries(t=t, x=np.zeros(2), y=np.zeros(2), yaw=np.radians([179.0, -179.0]))
    yaw = p.at(np.array([0.5]))["yaw"][0]
    assert abs(abs(math.degrees(yaw)) - 180.0) < 1e-9


def test_pings_outside_the_pose_series_or_in_a_gap_have_no_position(sim_vessel, geo):
    t = np.concatenate([np.arange(0, 10, 0.1), np.arange(20, 30, 0.1)])
    n = len(t)
    pose = georef.PoseSeries(t=t, x=t * 1.0, y=np.zeros(n), yaw=np.zeros(n))
    pings = {"center": (np.array([5.0, 15.0, 40.0]), np.array([6.0, 6.0, 6.0]))}
    s = pipeline.process(pipeline.SurveyData(pings=pings, pose=pose), sim_vessel, geo)
    f = s.columns["flags"]
    assert list((f & qc.FLAGS["no_pose"]) > 0) == [False, True, True]
    assert np.isfinite(s.columns["easting"][0]) and np.isnan(s.columns["easting"][1])
    assert len(s) == 3, "a sounding without a pose is flagged, never dropped"


def test_utm_zone_of_the_datum_and_enu_distances_preserved(geo):
    assert geo.epsg == 32639  # 53.4 E: UTM zone 39 North
    e, n = geo.enu_to_utm(np.array([0.0, 100.0]), np.array([0.0, 0.0]))
    lat, lon, _ = geo.enu_to_geodetic(np.array([100.0]), np.array([0.0]))
    _, _, dist = Geod(ellps="WGS84").inv(DATUM[1], DATUM[0], lon[0], lat[0])
    assert dist == pytest.approx(100.0, abs=1e-3)
    # the UTM grid is rotated against the map's East by the convergence (about 1.4 deg)
    conv = math.degrees(math.atan2(n[1] - n[0], e[1] - e[0]))
    assert 1.0 < conv < 2.0
    # distances in UTM are scaled by the zone's scale factor, within 0.1 %
    assert math.hypot(e[1] - e[0], n[1] - n[0]) == pytest.approx(100.0, rel=1e-3)


def test_geodesy_rejects_a_datum_outside_utm():
    with pytest.raises(ValueError):
        georef.Geodesy(89.0, 0.0)
