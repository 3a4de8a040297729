"""ros_convert: driver outputs -> messages (REP-145 unknowns, NaN for no data, ENU)."""

from __future__ import annotations

import math

import morvarid_drivers.compass as compass
import morvarid_drivers.gnss as gnss
import morvarid_drivers.imu as imu
import morvarid_drivers.ros_convert as ros_convert
import morvarid_drivers.sonar as sonar
import pytest
from sensor_msgs.msg import NavSatFix, NavSatStatus


def test_navsatfix_no_fix_is_nan_and_constants_match_the_message():
    fix = gnss.GnssFix(None, None, None, -1, 1, (0.0,) * 9, 0, 0, 0, None, None, "GGA")
    m = ros_convert.navsatfix(fix, 12.5, "gnss_link")
    assert math.isnan(m.latitude) and math.isnan(m.longitude) and math.isnan(m.altitude)
    assert m.status.status == NavSatStatus.STATUS_NO_FIX
    assert m.header.stamp.sec == 12 and m.header.stamp.nanosec == 500_000_000
    assert (gnss.STATUS_FIX, gnss.STATUS_SBAS_FIX, gnss.STATUS_GBAS_FIX) == (
        NavSatStatus.STATUS_FIX,
        NavSatStatus.STATUS_SBAS_FIX,
        NavSatStatus.STATUS_GBAS_FIX,
    )
    assert (gnss.SERVICE_GPS, gnss.SERVICE_GLONASS, gnss.SERVICE_COMPASS, gnss.SERVICE_GALILEO) == (
        NavSatStatus.SERVICE_GPS,
        NavSatStatus.SERVICE_GLONASS,
        NavSatStatus.SERVICE_COMPASS,
        NavSatStatus.SERVICE_GALILEO,
    )
    assert (gnss.COV_APPROXIMATED, gnss.COV_DIAGONAL_KNOWN, gnss.COV_KNOWN) == (
        NavSatFix.COVARIANCE_TYPE_APPROXIMATED,
        NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN,
        NavSatFix.COVARIANCE_TYPE_KNOWN,
    )


def test_twist_is_enu_with_horizontal_covariance():
    v = gnss.GnssVelocity(0.5, 1.0, math.hypot(0.5, 1.0), 0.46, 0.01, "RMC")
    m = ros_convert.twist(v, 1.0, "gnss_link")
    assert (m.twist.twist.linear.x, m.twist.twist.linear.y) == (0.5, 1.0)
    c = m.twist.covariance
    assert c[0] == c[7] == 0.01 and c[14] > 1e3


def test_heading_imu_marks_unmeasured_parts():
    h = compass.Heading(0.3, 1e-4, None, None, 72.8, "HDT")
    m = ros_convert.heading_imu(h, 1.0, "compass_link")
    assert 2 * math.atan2(m.orientation.z, m.orientation.w) == pytest.approx(0.3)
    assert m.angular_velocity_covariance[0] == -1.0
    assert m.linear_acceleration_covariance[0] == -1.0
    assert m.orientation_covariance[8] == 1e-4 and m.orientation_covariance[0] > 1e3


def test_imu_pashr_has_no_rates():
    s = imu.ImuSample(
        (0.0, 0.0, 0.0, 1.0), (1e-4,) + (0.0,) * 8, None, None, None, None, None, None, "PASHR"
    )
    m = ros_convert.imu(s, 1.0, "imu_link")
    assert m.orientation.w == 1.0 and m.orientation_covariance[0] == 1e-4
    assert m.angular_velocity_covariance[0] == -1.0
    assert m.linear_acceleration_covariance[0] == -1.0


def test_range_and_temperature():
    d = sonar.Depth("port", 6.5, 6.2, 0.3, "DPT")
    m = ros_convert.range_msg(d, 1.0, "sonar_port_link", 0.14, 0.3, 200.0)
    assert m.range == pytest.approx(6.5) and m.max_range == 200.0
    t = ros_convert.temperature(sonar.WaterTemperature("center", 19.8, 0.04), 1.0, "x")
    assert t.temperature == pytest.approx(19.8) and t.variance == pytest.approx(0.04)


def test_messages_maps_each_output_to_its_contract_topic():
    """The one output -> message mapping (driver nodes and the bag re-parser)."""
    gcfg, scfg = gnss.GnssConfig(time_ref_source="gps"), sonar.SonarConfig()
    ((topic, m),) = ros_convert.messages(gnss.GnssTime(1.7e9, "ZDA"), 2.0, "gnss_link", gcfg)
    assert topic == "gnss/time_reference" and m.source == "gps"
    ((topic, m),) = ros_convert.messages(sonar.Depth("stbd", 6.5, 6.2, 0.3, "DPT"), 1.0, "f", scfg)
    assert topic == "sonar/stbd/depth" and m.header.frame_id == "f"
    assert m.max_range == scfg.max_range and m.field_of_view == pytest.approx(scfg.field_of_view)
    temp = sonar.WaterTemperature("center", 19.8, 0.04)
    assert [t for t, _ in ros_convert.messages(temp, 1.0, "f", scfg)] == ["sonar/water_temperature"]
    assert ros_convert.messages(object(), 1.0, "f", scfg) == []
