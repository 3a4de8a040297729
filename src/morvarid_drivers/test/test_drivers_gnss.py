"""GNSS mapping rules (gnss.py): status, covariance, GLL fallback, velocity, time."""

from __future__ import annotations

import datetime as dt
import math
from dataclasses import replace

import morvarid_drivers.gnss as gnss
import pytest
from morvarid_drivers.core import DriverCore
from morvarid_drivers.framing import with_checksum
from morvarid_drivers.nmea import Reject

CFG = gnss.GnssConfig()


def make(cfg=CFG):
    return DriverCore(gnss.GnssMapper(cfg), gnss.SUPPORTED, cfg)


def feed(core, payloads, t=0.0):
    data = "".join(with_checksum(p) + "\r\n" for p in payloads).encode()
    return core.feed(data, t)[1]


def gga(tod="120000.00", q="1", hdop="0.9", lat="3651.38706", lon="05322.14000", talker="GP"):
    return (
        f"{talker}GGA,{tod},{lat},{'N' if lat else ''},{lon},{'E' if lon else ''},"
        f"{q},10,{hdop},-27.40,M,-18.20,M,,"
    )


def fixes(outs):
    return [o for o in outs if isinstance(o, gnss.GnssFix)]


@pytest.mark.parametrize(
    "quality,status",
    [
        ("0", gnss.STATUS_NO_FIX),
        ("1", gnss.STATUS_FIX),
        ("2", gnss.STATUS_SBAS_FIX),
        ("3", gnss.STATUS_FIX),
        ("4", gnss.STATUS_GBAS_FIX),
        ("5", gnss.STATUS_GBAS_FIX),
        ("6", gnss.STATUS_NO_FIX),
        ("8", gnss.STATUS_NO_FIX),
        ("9", gnss.STATUS_SBAS_FIX),
        ("", gnss.STATUS_NO_FIX),
    ],
)
def test_status_from_quality(quality, status):
    (fix,) = fixes(feed(make(), [gga(q=quality)]))
    assert fix.status == status
    assert fix.latitude == pytest.approx(36 + 51.38706 / 60)
    assert fix.altitude == pytest.approx(-27.40 - 18.20)  # MSL + geoid separation


def test_hdop_covariance_per_quality_uere():
    core = make()
    f1, f4 = fixes(feed(core, [gga("120000.00", "1", "0.9"), gga("120000.20", "4", "0.9")]))
    assert f1.covariance_type == gnss.COV_APPROXIMATED
    assert f1.covariance[0] == pytest.approx((0.9 * CFG.uere_gps) ** 2)
    assert f1.covariance[4] == f1.covariance[0]
    assert f1.covariance[8] == pytest.approx((CFG.vertical_factor * 0.9 * CFG.uere_gps) ** 2)
    assert f4.covariance[0] == pytest.approx((0.9 * CFG.uere_rtk_fixed) ** 2)


def test_no_fix_is_nan_not_zero_and_unknown_covariance():
    (fix,) = fixes(feed(make(), ["GPGGA,120000.00,,,,,0,00,,,M,,M,,"]))
    assert fix.latitude is None and fix.longitude is None and fix.altitude is None
    assert fix.hdop is None and fix.covariance_type == gnss.COV_UNKNOWN
    assert not fix.has_data


def test_fix_without_hdop_has_unknown_covariance():
    (fix,) = fixes(feed(make(), [gga(hdop="")]))
    assert fix.status == gnss.STATUS_FIX
    assert fix.covariance_type == gnss.COV_UNKNOWN and fix.covariance == (0.0,) * 9


def test_gst_covariance_when_recent():
    core = make()
    outs = feed(
        core,
        [
            "GPGST,120000.00,1.2,0.80,0.60,90.0,0.62,0.78,1.50",
            gga("120000.20"),
            gga("120003.00"),  # 3 s after the GST: too old, HDOP again
        ],
    )
    f_recent, f_old = fixes(outs)
    assert f_recent.covariance_type == gnss.COV_DIAGONAL_KNOWN
    assert f_recent.covariance[0] == pytest.approx(0.78**2)  # East = longitude sigma
    assert f_recent.covariance[4] == pytest.approx(0.62**2)  # North = latitude sigma
    assert f_recent.covariance[8] == pytest.approx(1.50**2)
    assert f_old.covariance_type == gnss.COV_APPROXIMATED


def test_gst_error_ellipse_when_axis_sigmas_missing():
    core = make()
    outs = feed(core, ["GPGST,120000.00,1.2,2.00,1.00,30.0,,,", gga("120000.00")])
    (fix,) = fixes(outs)
    assert fix.covariance_type == gnss.COV_KNOWN
    c = fix.covariance
    th = math.radians(30.0)  # major axis 30 deg East of North
    u = (math.sin(th), math.cos(th))
    # variance along the major axis is 2^2, across it 1^2
    along = c[0] * u[0] ** 2 + 2 * c[1] * u[0] * u[1] + c[4] * u[1] ** 2
    assert along == pytest.approx(4.0)
    assert c[0] + c[4] == pytest.approx(5.0)
    assert c[1] == c[3]


def test_service_from_talker():
    for talker, service in (
        ("GP", gnss.SERVICE_GPS),
        ("GL", gnss.SERVICE_GLONASS),
        ("GA", gnss.SERVICE_GALILEO),
        ("BD", gnss.SERVICE_COMPASS),
        ("GB", gnss.SERVICE_COMPASS),
        ("01", gnss.SERVICE_GPS),
    ):
        (fix,) = fixes(feed(make(), [gga(talker=talker)]))
        assert fix.service == service
    (fix,) = fixes(feed(make(), [gga(talker="GN")]))
    assert fix.service & gnss.SERVICE_GPS and fix.service & gnss.SERVICE_GLONASS


def test_gll_only_without_gga():
    gll = "GPGLL,3651.38706,N,05322.14000,E,120000.00,A,D"
    core = make()
    (fix,) = fixes(feed(core, [gll], t=0.0))
    assert fix.source == "GLL" and fix.status == gnss.STATUS_SBAS_FIX
    assert fix.covariance_type == gnss.COV_UNKNOWN  # no HDOP seen
    (fix,) = fixes(feed(core, [gga("120000.20")], t=0.2))
    assert fix.source == "GGA"
    # one fix per epoch: a GLL of the GGA's epoch gives none, one of a new epoch does
    assert fixes(feed(core, [gll.replace("120000.00", "120000.20")], t=0.3)) == []
    assert core.mapper.fix_same_epoch == 1
    (fix,) = fixes(feed(core, [gll.replace("120000.00", "120000.40")], t=0.4))
    assert fix.source == "GLL"
    # later, with GSA HDOP
    outs = feed(
        core,
        [
            "GPGSA,A,3,02,05,12,15,18,24,25,29,,,,,1.5,0.9,1.3",
            gll.replace("120000.00", "120005.00"),
        ],
        t=5.0,
    )
    (fix,) = fixes(outs)
    assert fix.covariance_type == gnss.COV_APPROXIMATED
    assert fix.covariance[0] == pytest.approx((0.9 * CFG.uere_dgps) ** 2)
    (void,) = fixes(feed(make(), [gll.replace(",A,D", ",V,N")]))
    assert void.status == gnss.STATUS_NO_FIX


def test_velocity_enu_from_rmc_and_vtg():
    core = make(replace(CFG, velocity_source="VTG"))
    (v,) = feed(core, ["GPVTG,30.0,T,25.0,M,1.944,N,3.600,K,A"])
    assert v.speed == pytest.approx(1.0)  # km/h field used
    assert v.east == pytest.approx(0.5) and v.north == pytest.approx(math.sqrt(3) / 2)
    assert v.variance == pytest.approx(CFG.velocity_sigma**2)
    core = make(replace(CFG, time_source="ZDA"))
    rmc = "GPRMC,120000.00,A,3651.38706,N,05322.14000,E,2.000,270.0,150618,5.3,E,A"
    fix, v = feed(core, [rmc])  # no GGA: RMC (status A) gives the epoch's fix too
    assert fix.source == "RMC" and fix.quality == 1
    assert v.east == pytest.approx(-2.0 * 1852 / 3600) and v.north == pytest.approx(0.0, abs=1e-12)
    # a stationary receiver leaves the course empty: zero velocity, course unknown
    (v,) = feed(make(replace(CFG, velocity_source="VTG")), ["GPVTG,,T,,M,0.000,N,0.000,K,A"])
    assert (v.east, v.north, v.course) == (0.0, 0.0, None)


def test_old_vtg_layout_without_unit_letters():
    (v,) = feed(make(replace(CFG, velocity_source="VTG")), ["GPVTG,90.0,85.0,1.944,3.600"])
    assert v.east == pytest.approx(1.0) and abs(v.north) < 1e-12


def test_rmc_preferred_over_vtg_and_void_rmc_gives_no_velocity():
    core = make()
    rmc = "GPRMC,120000.00,A,3651.38706,N,05322.14000,E,2.000,90.0,150618,,,A"
    outs = feed(core, [rmc, "GPVTG,90.0,T,,M,2.000,N,3.704,K,A"], t=0.0)
    assert [o.source for o in outs if isinstance(o, gnss.GnssVelocity)] == ["RMC"]
    void = "GPRMC,120001.00,V,,,,,,,150618,,,N"
    feed(core, [void], t=1.0)
    assert core.stats.no_data["RMC"] == 1
    outs = feed(core, ["GPVTG,90.0,T,,M,2.000,N,3.704,K,A"], t=3.5)  # RMC absent 3.5 s
    assert [o.source for o in outs] == ["VTG"]


def test_time_reference_sources_and_midnight_rollover():
    core = make()
    outs = feed(core, ["GPZDA,235959.80,31,12,2023,00,00"])
    assert outs[0].utc == pytest.approx(
        dt.datetime(2023, 12, 31, 23, 59, 59, 800000, dt.UTC).timestamp()
    )
    # GGA only after that (ZDA absent for longer than source_timeout): GGA gives the time
    outs = feed(core, [gga("000000.20")], t=5.0)
    (t,) = [o for o in outs if isinstance(o, gnss.GnssTime)]
    assert t.source == "GGA"
    assert t.utc == pytest.approx(dt.datetime(2024, 1, 1, 0, 0, 0, 200000, dt.UTC).timestamp())
    assert fixes(outs)[0].utc == t.utc
    assert core.mapper.clock.rollovers == 1


def test_gga_without_known_date_gives_no_time():
    outs = feed(make(), [gga()])
    assert [type(o) for o in outs] == [gnss.GnssFix]
    assert outs[0].utc is None


def test_rmc_time_when_no_zda():
    outs = feed(make(), ["GPRMC,080000.00,A,3651.38706,N,05322.14000,E,0.0,,150618,,,A"])
    (t,) = [o for o in outs if isinstance(o, gnss.GnssTime)]
    assert t.source == "RMC"
    assert t.utc == pytest.approx(1529049600.0)  # 2018-06-15 08:00:00 UTC


def test_time_going_backwards_is_stale_then_accepted_as_a_reset():
    core = make()
    feed(core, [gga("120010.00")])
    for k in range(CFG.max_time_backwards - 1):
        assert feed(core, [gga(f"12000{k}.00")]) == []
    assert core.stats.rejected[Reject.STALE] == CFG.max_time_backwards - 1
    assert core.mapper.time_backwards == CFG.max_time_backwards - 1
    (fix,) = fixes(feed(core, [gga("120005.00")]))  # the receiver insists: new time base
    assert fix.status == gnss.STATUS_FIX
    assert core.mapper.diagnostics()["time_resets"] == 1
    assert fixes(feed(core, [gga("120005.20")]))  # and goes on from there


def test_repeated_sentence_is_stale_but_same_second_new_content_is_not():
    core = make()
    feed(core, [gga("120000")])
    assert feed(core, [gga("120000")]) == []  # the identical sentence again
    assert core.stats.rejected[Reject.STALE] == 1
    # a 1 s time resolution receiver at 5 Hz: same time, different position
    assert fixes(feed(core, [gga("120000", lat="3651.38710")]))


def test_midnight_is_not_taken_for_time_going_backwards():
    core = make()
    feed(core, [gga("235959.80")])
    assert fixes(feed(core, [gga("000000.00")]))
    assert core.stats.rejected[Reject.STALE] == 0


def test_garbage_fields_are_unparsable_not_crashes():
    core = make()
    feed(core, [gga(q="x"), gga(lat="36xx.38706"), "GPZDA,120000.00,32,13,2023,00,00"])
    assert core.stats.rejected[Reject.UNPARSABLE] == 3
    assert "GGA" in core.stats.last_error or "ZDA" in core.stats.last_error


def test_config_validation():
    with pytest.raises(ValueError):
        replace(CFG, uere_gps=0.0).validate()
    with pytest.raises(ValueError):
        replace(CFG, velocity_source="GSV").validate()
    with pytest.raises(ValueError):
        replace(CFG, stale_timeout=10.0, lost_timeout=5.0).validate()
    CFG.validate()


def test_diagnostics_carry_the_latest_fix_quality():
    mapper = gnss.GnssMapper(CFG)
    core = DriverCore(mapper, gnss.SUPPORTED, CFG)
    assert mapper.diagnostics()["fix_quality"] == "none yet"
    feed(core, [gga(q="4", hdop="0.7")], t=1.0)
    d = mapper.diagnostics()
    assert (d["fix_quality"], d["satellites"], d["hdop"]) == ("4 RTK fixed", 10, "0.7")
    feed(core, [gga(tod="120001.00", q="0", lat="", lon="")], t=2.0)
    assert mapper.diagnostics()["fix_quality"] == "no fix"
