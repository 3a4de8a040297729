"""Compass mapping (compass.py): HDT/HDG/HDM -> ENU yaw, ROT -> yaw rate, preference."""

from __future__ import annotations

import math
from dataclasses import replace

import morvarid_drivers.compass as compass
import pytest
from morvarid_drivers.core import DriverCore
from morvarid_drivers.framing import with_checksum

CFG = compass.CompassConfig()


def make(cfg=CFG):
    return DriverCore(compass.CompassMapper(cfg), compass.SUPPORTED, cfg)


def feed(core, payloads, t=0.0):
    data = "".join(with_checksum(p) + "\r\n" for p in payloads).encode()
    return core.feed(data, t)[1]


@pytest.mark.parametrize(
    "heading,yaw",
    [
        (0.0, math.pi / 2),
        (90.0, 0.0),
        (180.0, -math.pi / 2),
        (270.0, -math.pi),
        (45.0, math.pi / 4),
    ],
)
def test_true_heading_to_enu_yaw(heading, yaw):
    (h,) = feed(make(), [f"HCHDT,{heading:.1f},T"])
    assert math.isclose(compass.wrap_pi(h.yaw - yaw), 0.0, abs_tol=1e-12)
    assert h.yaw_variance == pytest.approx(math.radians(CFG.heading_sigma_deg) ** 2)
    assert compass.yaw_to_heading(h.yaw) == pytest.approx(heading % 360.0)


def test_hdg_deviation_and_variation_applied():
    (h,) = feed(make(), ["HCHDG,100.0,1.2,W,5.3,E"])
    assert h.true_heading_deg == pytest.approx(100.0 - 1.2 + 5.3)
    assert h.source == "HDG"
    # empty deviation/variation fall back to the parameters
    cfg = replace(CFG, declination_deg=-3.0, deviation_deg=0.5)
    (h,) = feed(make(cfg), ["HCHDG,100.0,,,,"])
    assert h.true_heading_deg == pytest.approx(100.0 + 0.5 - 3.0)
    (h,) = feed(make(cfg), ["HCHDG,359.0,0.0,E,2.0,E"])
    assert h.true_heading_deg == pytest.approx(1.0)  # wraps through North


def test_hdm_with_declination():
    (h,) = feed(make(replace(CFG, declination_deg=5.3)), ["HCHDM,10.0,M"])
    assert h.true_heading_deg == pytest.approx(15.3)
    assert h.yaw_variance == pytest.approx(math.radians(CFG.magnetic_sigma_deg) ** 2)


def test_preference_hdt_over_hdg_until_hdt_stops():
    core = make()
    outs = feed(core, ["HCHDT,10.0,T", "HCHDG,5.0,0.0,E,5.3,E"], t=0.0)
    assert [h.source for h in outs] == ["HDT"]
    outs = feed(core, ["HCHDG,5.0,0.0,E,5.3,E"], t=CFG.source_timeout + 0.5)
    assert [h.source for h in outs] == ["HDG"]
    forced = make(replace(CFG, heading_source="HDG"))
    assert [h.source for h in feed(forced, ["HCHDT,10.0,T", "HCHDG,5.0,0.0,E,5.3,E"])] == ["HDG"]


def test_rot_gives_yaw_rate_while_recent():
    core = make()
    # 180 deg/min to starboard = 3 deg/s clockwise = -3 deg/s in ENU
    outs = feed(core, ["TIROT,180.0,A", "HCHDT,10.0,T"], t=0.0)
    assert outs[0].yaw_rate == pytest.approx(-math.radians(3.0))
    assert outs[0].yaw_rate_variance == pytest.approx(math.radians(CFG.rot_sigma_deg_s) ** 2)
    (late,) = feed(core, ["HCHDT,10.5,T"], t=CFG.rot_max_age + 0.1)
    assert late.yaw_rate is None
    feed(core, ["TIROT,-60.0,V"], t=1.0)  # invalid status: no rate
    assert core.stats.no_data["ROT"] == 1


def test_empty_and_out_of_range_heading():
    core = make()
    assert feed(core, ["HCHDT,,T", "HCHDT,361.0,T"]) == []
    assert core.stats.no_data["HDT"] == 1
    assert core.stats.rejected_total == 1
