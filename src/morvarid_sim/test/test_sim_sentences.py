"""Sentence generators, the pure engine's device streams, faults and determinism."""

from __future__ import annotations

import math
import re
from dataclasses import replace

import numpy as np
import pymap3d
import pynmea2
import pytest
from morvarid_sim.engine import SimEngine

from morvarid_sim import sentences as nm
from morvarid_sim.config import DEVICES, SimConfig, parse_dropouts, parse_windows

UTC = 1529049600.0 + 12.2  # 2018-06-15 08:00:12.2
VN_RE = re.compile(
    r"^\$VNYMR,"
    + ",".join([r"[+-]\d{3}\.\d{3}"] * 3 + [r"[+-]\d\.\d{4}"] * 3)
    + ","
    + ",".join([r"[+-]\d{2}\.\d{3}"] * 3 + [r"[+-]\d\.\d{5}"] * 3)
    + r"\*([0-9A-F]{2})\r\n$"
)


def vn_ok(line: str) -> bool:
    m = VN_RE.match(line)
    return bool(m) and int(m.group(1), 16) == nm.checksum(line[1 : line.rindex("*")])


def lines_of(out) -> list[tuple[str, str]]:
    res = []
    for dev, data in out:
        text = data.decode("ascii")
        assert text.endswith("\r\n")
        for line in text.split("\r\n")[:-1]:
            res.append((dev, line + "\r\n"))
    return res


def test_generators_parse_with_checksum_and_round_trip():
    lat, lon = 36.856451, 53.369
    cases = [
        nm.gga(UTC, lat, lon, -1.23),
        nm.gga_nofix(UTC),
        nm.rmc(UTC, lat, lon, 1.2, 91.0, 5.3),
        nm.rmc_nofix(UTC),
        nm.vtg(91.0, 5.3, 1.2),
        nm.vtg_nofix(),
        nm.gst(UTC, 0.73, 0.73, 1.5),
        nm.hdt(359.96),
        nm.hdg(85.0, -2.5),
        nm.dbt(5.7),
        nm.dpt(5.7, 0.3, 100.0),
        nm.dbt_nodepth(),
        nm.dpt_nodepth(0.3, 100.0),
        nm.mtw(19.5),
    ]
    for s in cases:
        assert s.endswith("\r\n") and s.count("\r\n") == 1
        pynmea2.parse(s.strip(), check=True)
    gga = pynmea2.parse(cases[0].strip(), check=True)
    assert gga.latitude == pytest.approx(lat, abs=1e-7)
    assert gga.longitude == pytest.approx(lon, abs=1e-7)
    assert gga.lat == "3651.38706" and gga.lon == "05322.14000"  # ddmm.mmmmm, dddmm.mmmmm
    assert gga.timestamp.strftime("%H%M%S.%f") == "080012.200000"
    rmc = pynmea2.parse(cases[2].strip(), check=True)
    assert rmc.datestamp.isoformat() == "2018-06-15"
    assert float(rmc.spd_over_grnd) == pytest.approx(1.2 * 3600 / 1852, abs=0.01)
    assert cases[7].startswith("$HCHDT,0.0,T*")  # never 360.0
    hdg = pynmea2.parse(cases[8].strip())
    assert (float(hdg.variation), hdg.var_dir) == (2.5, "W")
    dbt = pynmea2.parse(cases[9].strip())
    assert float(dbt.depth_meters) == 5.7 and float(dbt.depth_feet) == pytest.approx(18.7)
    assert pynmea2.parse(cases[1].strip()).gps_qual == 0


def test_lat_lon_format_edges():
    assert nm.fmt_lat(36.9999999999) == ("3700.00000", "N")  # no '60.00000' minutes
    assert nm.fmt_lat(-0.5) == ("0030.00000", "S")
    assert nm.fmt_lon(-120.25) == ("12015.00000", "W")
    assert nm.fmt_time(86399.999) == "000000.00"
    assert nm.fmt_time(3661.25) == "010101.25"


def test_vnymr_layout_and_checksum():
    s = nm.vnymr(270.0, -1.5, 0.25, (0.27, -0.01, 0.385), (0.1, -0.2, -9.81), (0.0, 0.01, -0.2))
    assert vn_ok(s), s
    assert s.startswith("$VNYMR,+270.000,-001.500,+000.250,+0.2700,-0.0100,+0.3850,")
    body = s[1 : s.rindex("*")]
    assert s[s.rindex("*") + 1 : -2] == f"{nm.checksum(body):02X}"
    assert not vn_ok(s.replace("+270.000", "+270.001"))


def test_corrupt_and_truncate_break_the_sentence():
    rng = np.random.default_rng(0)
    good = nm.gga(UTC, 36.8, 53.3, 0.0)
    for _ in range(50):
        bad = nm.corrupt(good, rng)
        assert bad != good and len(bad) == len(good) and bad.endswith("\r\n")
        with pytest.raises(pynmea2.ParseError):  # checksum (or framing) error
            pynmea2.parse(bad.strip(), check=True)
        cut = nm.truncate(good, rng)
        assert len(cut) < len(good) and cut.endswith("\r\n") and "*" not in cut
        with pytest.raises(pynmea2.ParseError):
            pynmea2.parse(cut.strip(), check=True)
    vn = nm.vnymr(1.0, 2.0, 3.0, (0, 0, 0), (0, 0, -9.81), (0, 0, 0))
    assert not vn_ok(nm.corrupt(vn, rng))


def run_engine(cfg: SimConfig, seconds: float, cmd=(60.0, 62.0)):
    eng = SimEngine(cfg)
    out = []
    for _ in range(round(seconds / cfg.dt)):
        out.extend((eng.t, dev, data) for dev, data in [(d, b) for d, b in eng.step(*cmd)])
    return eng, out


def test_engine_streams_rates_and_every_sentence_valid():
    eng, out = run_engine(SimConfig(u0=1.0), 20.0)
    counts = {d: 0 for d in DEVICES}
    talkers = {d: set() for d in DEVICES}
    for _, dev, data in out:
        for _, line in lines_of([(dev, data)]):
            counts[dev] += 1
            if dev == "imu":
                assert vn_ok(line), line
                talkers[dev].add("VNYMR")
            else:
                msg = pynmea2.parse(line.strip(), check=True)
                talkers[dev].add(msg.talker + msg.sentence_type)
    assert talkers["gnss"] == {"GPGGA", "GPRMC", "GPVTG", "GPGST"}
    assert talkers["compass"] == {"HCHDT", "HCHDG"}
    assert talkers["imu"] == {"VNYMR"}
    assert talkers["sonar_center"] == {"SDDBT", "SDDPT", "SDMTW"}
    assert talkers["sonar_port"] == talkers["sonar_stbd"] == {"SDDBT", "SDDPT"}
    assert counts["gnss"] == 4 * 5 * 20
    assert counts["compass"] == 2 * 10 * 20
    assert counts["imu"] == 50 * 20
    assert counts["sonar_center"] == 3 * 5 * 20 and counts["sonar_port"] == 2 * 5 * 20
    # epochs on whole multiples of the period, UTC from start_epoch + sim time
    gnss_t = [t for t, dev, _ in out if dev == "gnss"]
    np.testing.assert_allclose(np.diff(gnss_t), 0.2, atol=1e-9)
    first = next(d for t, dev, d in out if dev == "gnss").decode().split("\r\n")[0]
    assert pynmea2.parse(first).timestamp.strftime("%H%M%S.%f") == "080000.200000"
    assert eng.counters.devices["gnss"].sentences == counts["gnss"]


def _gga_fixes(out, datum):
    pts = []
    for t, dev, data in out:
        if dev != "gnss":
            continue
        for _, line in lines_of([(dev, data)]):
            msg = pynmea2.parse(line.strip(), check=True)
            if msg.sentence_type == "GGA" and msg.gps_qual:
                e, n, _ = pymap3d.geodetic2enu(msg.latitude, msg.longitude, 0.0, *datum)
                pts.append((t, e, n))
    return np.array(pts)


def test_gnss_error_model_statistics():
    cfg = SimConfig(gnss_bias_tau=20.0)  # short bias time so 600 s average it out
    eng = SimEngine(cfg)
    out = []
    for _ in range(round(600 / cfg.dt)):  # boat at rest at the origin
        out.extend((eng.t, d, b) for d, b in eng.step(0.0, 0.0) if d == "gnss")
    pts = _gga_fixes(out, (cfg.datum_lat, cfg.datum_lon, cfg.datum_alt))
    err = pts[:, 1:]
    sigma = math.hypot(0.7, 0.2)
    assert np.abs(err.mean(axis=0)).max() < 0.15
    np.testing.assert_allclose(err.std(axis=0), sigma, rtol=0.1)
    # GST reports that sigma
    gst = next(
        pynmea2.parse(line.strip())
        for _, d, b in out
        for _, line in lines_of([(d, b)])
        if "GST" in line
    )
    assert float(gst.std_dev_latitude) == pytest.approx(sigma, abs=0.006)


def test_gnss_tracks_true_position_and_velocity():
    cfg = SimConfig(gnss_noise=0.0, gnss_bias_sigma=0.0, gnss_vel_noise=0.0, yaw0=0.5, u0=1.0)
    eng = SimEngine(cfg)
    for _ in range(500):
        out = eng.step(60.0, 60.0)
    gnss = [b for d, b in out if d == "gnss"]
    assert gnss, "t = 5.00 s is a GNSS epoch"
    text = gnss[0].decode().split("\r\n")
    gga, rmc, vtg = (pynmea2.parse(s) for s in text[:3])
    x, y, psi, u, v, _ = eng.sim.state
    e, n, _ = pymap3d.geodetic2enu(gga.latitude, gga.longitude, 0.0, 36.856451, 53.369, 0.0)
    assert e == pytest.approx(x, abs=0.02) and n == pytest.approx(y, abs=0.02)
    cog = math.degrees(math.atan2(u * math.cos(psi) - v * math.sin(psi), u * math.sin(psi)))
    assert float(vtg.true_track) == pytest.approx(cog % 360, abs=0.06)
    assert float(vtg.spd_over_grnd_kmph) == pytest.approx(math.hypot(u, v) * 3.6, abs=0.006)
    assert rmc.status == "A"


def test_compass_imu_and_sonar_truth():
    cfg = SimConfig(
        compass_noise_deg=0.0,
        imu_yaw_noise_deg=0.0,
        imu_tilt_noise_deg=0.0,
        imu_gyro_noise=0.0,
        imu_accel_noise=0.0,
        imu_mag_noise=0.0,
        sonar_noise=0.0,
        sonar_noise_b=0.0,
        sonar_latency=0.0,
        sonar_beam_width_deg=0.0,
        sonar_spike_rate=0.0,
        sonar_double_echo_rate=0.0,
        sonar_dropout_rate=0.0,
        magnetic_variation_deg=5.0,
        yaw0=math.radians(90.0),  # heading North: port sounder is West of the centre one
        u0=1.0,
        seabed_slope_north=0.0,
        seabed_relief=0.0,
    )
    cfg = replace(cfg, seabed_file="")
    eng = SimEngine(cfg)
    eng.seabed.params = replace(eng.seabed.params, slope_east=0.5)  # deeper to the East
    for _ in range(100):
        out = dict(eng.step(40.0, 80.0))  # turning to port (CCW)
    hdt, hdg = (pynmea2.parse(s) for s in out["compass"].decode().split("\r\n")[:2])
    psi = eng.sim.state[2]
    assert float(hdt.heading) == pytest.approx((90 - math.degrees(psi)) % 360, abs=0.06)
    assert float(hdg.heading) == pytest.approx(float(hdt.heading) - 5.0, abs=0.11)
    vals = [float(x) for x in out["imu"].decode()[7:].split("*")[0].split(",")]
    yaw, pitch, roll = vals[:3]
    assert yaw == pytest.approx((90 - math.degrees(psi)) % 360, abs=0.001)
    assert pitch == 0 and roll == 0
    assert vals[8] == pytest.approx(-9.807, abs=0.001)  # specific force z FRD when level
    assert vals[11] == pytest.approx(-eng.sim.state[5], abs=1e-5)  # gyro z FRD = -r
    assert eng.sim.state[5] > 0.01
    # the centripetal acceleration points to port (the turn centre): FRD y negative
    assert vals[7] < 0
    depth = {}
    for name in ("sonar_port", "sonar_center", "sonar_stbd"):
        dbt = pynmea2.parse(out[name].decode().split("\r\n")[0])
        depth[name] = float(dbt.depth_meters)
        assert depth[name] == pytest.approx(eng.depth_at(name) - 0.3, abs=0.006)
    # heading about North-West after the turn: port sounder further West = shallower
    assert depth["sonar_port"] < depth["sonar_center"] < depth["sonar_stbd"]
    mtw = pynmea2.parse(out["sonar_center"].decode().split("\r\n")[2])
    assert float(mtw.temperature) == 20.0


def test_same_seed_same_bytes_other_seed_differs():
    cfg = SimConfig(u0=1.0, current_east=0.1, gust_force=10.0, wave_moment=2.0)
    _, a = run_engine(cfg, 5.0)
    _, b = run_engine(cfg, 5.0)
    _, c = run_engine(replace(cfg, noise_seed=2), 5.0)
    assert a == b
    assert [x[2] for x in a] != [x[2] for x in c]


def test_gnss_outage_silent_and_nofix():
    cfg = SimConfig(gnss_outages="[[2.0, 4.0], [6, 6.5]]")
    eng, out = run_engine(cfg, 8.0)
    gnss_t = [t for t, d, _ in out if d == "gnss"]
    assert not any(2.0 <= t < 4.0 or 6.0 <= t < 6.5 for t in gnss_t)
    assert any(1.8 <= t < 2.0 for t in gnss_t) and any(4.0 <= t < 4.3 for t in gnss_t)
    assert eng.counters.outage_epochs == 10 + 3
    eng2, out2 = run_engine(replace(cfg, gnss_outage_mode="nofix"), 8.0)
    for t, d, data in out2:
        if d == "gnss" and 2.0 <= t < 4.0:
            msgs = [pynmea2.parse(s, check=True) for s in data.decode().split("\r\n")[:-1]]
            assert [m.sentence_type for m in msgs] == ["GGA", "RMC", "VTG"]
            assert msgs[0].gps_qual == 0 and msgs[1].status == "V"
    # other devices' streams are not touched by the outage
    assert [x for x in out if x[1] == "imu"] == [x for x in out2 if x[1] == "imu"]


def test_corrupt_and_truncate_rates_and_counts():
    cfg = SimConfig(corrupt_rate=0.2, truncate_rate=0.1, fault_devices=["gnss", "imu"])
    eng, out = run_engine(cfg, 40.0)
    bad = {"gnss": 0, "imu": 0}
    total = {"gnss": 0, "imu": 0}
    for dev, line in lines_of([(d, b) for _, d, b in out]):
        if dev == "imu":
            ok = vn_ok(line)
        else:
            try:
                pynmea2.parse(line.strip(), check=True)
                ok = True
            except pynmea2.ParseError:
                ok = False
            if dev not in bad:  # devices without faults stay clean
                assert ok, (dev, line)
                continue
        total[dev] += 1
        bad[dev] += not ok
    for dev in ("gnss", "imu"):
        c = eng.counters.devices[dev]
        assert bad[dev] == c.corrupted + c.truncated
        frac = bad[dev] / total[dev]
        assert 0.2 < frac < 0.36, (dev, frac)  # 0.1 + 0.9 * 0.2 = 0.28 expected
    # seeded: the same faults again
    _, out2 = run_engine(cfg, 40.0)
    assert out == out2


def test_device_dropout_window():
    cfg = SimConfig(device_dropouts="[[compass, 1.0, 2.5], [sonar_stbd, 3.0, -1]]")
    eng = SimEngine(cfg)
    seen = []
    for _ in range(400):
        out = eng.step(0.0, 0.0)
        seen.append((eng.t, dict(eng.present), {d for d, _ in out}))
    for t, present, devs in seen:
        assert present["compass"] == (not 1.0 <= t < 2.5)
        assert present["sonar_stbd"] == (t < 3.0)
        if not present["compass"]:
            assert "compass" not in devs
    assert any("compass" in devs for t, _, devs in seen if t >= 2.5)
    assert eng.counters.devices["compass"].suppressed == 2 * 15


def test_fault_parameter_parsing():
    assert parse_windows("") == [] and parse_windows("[[1, 2.5]]") == [(1.0, 2.5)]
    assert parse_dropouts("[[gnss, 1, -1]]") == [("gnss", 1.0, math.inf)]
    for bad in ("[[2, 1]]", "[1, 2]", "{a: 1}", "[[1, 2"):
        with pytest.raises(ValueError):
            parse_windows(bad)
    with pytest.raises(ValueError):
        parse_dropouts("[[radar, 1, 2]]")
    with pytest.raises(ValueError):
        SimConfig(gnss_outage_mode="dark").validate()
    with pytest.raises(ValueError):
        SimConfig(hull="titanic").validate()
    with pytest.raises(ValueError):
        SimConfig(imu_rate=500.0).validate()


def test_compass_bias_shifts_hdt_and_hdg_only():
    """compass_bias_deg: a constant compass error (clockwise +); the IMU yaw stays true."""
    quiet = dict(compass_noise_deg=0.0, imu_yaw_noise_deg=0.0, magnetic_variation_deg=5.0)
    out = {}
    for bias in (0.0, -12.5):
        eng = SimEngine(SimConfig(compass_bias_deg=bias, yaw0=math.radians(30.0), **quiet))
        for _ in range(10):
            step = dict(eng.step(0.0, 0.0))
        hdt, hdg = (pynmea2.parse(s) for s in step["compass"].decode().split("\r\n")[:2])
        imu_yaw = float(step["imu"].decode()[7:].split(",")[0])
        out[bias] = (float(hdt.heading), float(hdg.heading), imu_yaw)
    assert out[0.0][0] == pytest.approx(60.0, abs=0.06)
    assert out[-12.5][0] == pytest.approx(60.0 - 12.5, abs=0.06)
    assert out[-12.5][1] == pytest.approx(60.0 - 12.5 - 5.0, abs=0.11)
    assert out[-12.5][2] == pytest.approx(out[0.0][2], abs=1e-6) == pytest.approx(60.0, abs=1e-3)
    with pytest.raises(ValueError):
        SimConfig(compass_bias_deg=float("nan")).validate()


def test_sounder_latency_bumps_and_gross_errors():
    """The sounder reports the depth where it was ``sonar_latency`` ago; the seabed's
    bumps are there; the default error model makes spikes, double echoes, dropouts."""
    cfg = SimConfig(
        sonar_noise=0.0, sonar_noise_b=0.0, sonar_beam_width_deg=0.0, sonar_latency=0.5,
        sonar_spike_rate=0.0, sonar_double_echo_rate=0.0, sonar_dropout_rate=0.0,
        u0=1.0, seabed_relief=0.0, seabed_slope_north=0.0,
        seabed_bumps="[[0.0, 0.0, 1.0, 3.0]]",
    )  # fmt: skip
    eng = SimEngine(cfg)
    eng.seabed.params = replace(eng.seabed.params, slope_east=0.5)
    assert eng.seabed.depth(0.0, 0.0) == pytest.approx(cfg.seabed_depth0 - 1.0)
    for _ in range(100):
        out = dict(eng.step(60.0, 60.0))
    x, y, psi, u, v, _ = eng.sim.state
    back = x - 0.5 * (u * math.cos(psi) - v * math.sin(psi))
    dbt = pynmea2.parse(out["sonar_center"].decode().split("\r\n")[0])
    want = eng.seabed.depth(back, y - 0.5 * (u * math.sin(psi) + v * math.cos(psi))) - 0.3
    assert float(dbt.depth_meters) == pytest.approx(want, abs=0.006)
    assert abs(eng.depth_at("sonar_center") - 0.3 - want) > 0.1  # the latency shows
    eng = SimEngine(SimConfig(u0=1.0))
    for _ in range(120_00):
        eng.step(60.0, 60.0)
    ev = {}
    for name in ("sonar_port", "sonar_center", "sonar_stbd"):
        for k, n in eng.counters.sonar_events[name].items():
            ev[k] = ev.get(k, 0) + n
    assert sum(ev.values()) == 3 * 600 and ev["ok"] > 0.97 * 1800  # 1 % gross errors
    assert {"spike", "double_echo", "dropout"} <= set(ev), ev


def test_tag_times_prefix_every_sentence_with_its_sim_time():
    from morvarid_common.framing import LineAssembler, tag_time

    eng, out = run_engine(SimConfig(u0=1.0, tag_times=True), 2.0)
    n = 0
    for t, dev, data in out:
        for frame in LineAssembler(160).feed(data):
            assert frame.tag is not None, (dev, frame.text)
            assert tag_time(frame.tag) == (pytest.approx(t, abs=5e-4), True)
            n += 1
    assert n > 200
    _, plain = run_engine(SimConfig(u0=1.0), 0.5)
    assert all(b"\\" not in data for _, _, data in plain)


def test_staggered_devices_never_share_a_step_with_an_imu_sample():
    _, out = run_engine(SimConfig(u0=1.0, stagger_devices=True), 2.0)
    steps = {}
    for t, dev, _ in out:
        steps.setdefault(round(t, 3), set()).add(dev)
    imu_steps = [s for s, devs in steps.items() if "imu" in devs]
    assert len(imu_steps) == 100
    assert all(steps[s] == {"imu"} for s in imu_steps)
    assert sum("gnss" in devs for devs in steps.values()) == 10
