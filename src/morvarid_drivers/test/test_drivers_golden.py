"""Golden serial captures (test/data/*.log, written by test/data/make_golden.py).

Each capture holds known framing faults at known epochs; the counts asserted here follow
from the list of faults in make_golden.py, and the values from the sentences' text.
Every capture is also fed in random chunk sizes: the results must not change.
"""

from __future__ import annotations

import datetime as dt
import math
import random
from collections import Counter
from dataclasses import replace
from pathlib import Path

import morvarid_drivers.compass as compass
import morvarid_drivers.gnss as gnss
import morvarid_drivers.imu as imu
import morvarid_drivers.sonar as sonar
import pytest
from morvarid_drivers.core import DriverCore
from morvarid_drivers.nmea import Reject

DATA = Path(__file__).parent / "data"


def run(name, core, seed=None):
    data = (DATA / name).read_bytes()
    if seed is None:
        frames, outs = core.feed(data, 1.0)
        return frames, outs
    rng = random.Random(seed)
    frames, outs, i = [], [], 0
    while i < len(data):
        n = rng.randint(1, 64)
        f, o = core.feed(data[i : i + n], 1.0)
        frames += f
        outs += o
        i += n
    return frames, outs


def rejected(core):
    return {r.value: n for r, n in core.stats.rejected.items() if n}


def gnss_core(cfg=None):
    cfg = cfg or gnss.GnssConfig()
    return DriverCore(gnss.GnssMapper(cfg), gnss.SUPPORTED, cfg)


@pytest.mark.parametrize("seed", [None, 1, 2, 3])
def test_gnss_receiver_capture(seed):
    core = gnss_core()
    frames, outs = run("gnss_receiver.log", core, seed)
    # 16 epochs + 1 final GGA; e7's GGA corrupted (its RMC gives the fix), e8's GGA is
    # 88 characters (over NMEA's 82: accepted, counted); e14 resends e13's GGA
    assert rejected(core) == {
        "bad_checksum": 1,  # e7: corrupted GGA
        "stale": 1,  # e14: the previous GGA again (time going back 0.2 s)
        "no_checksum": 2,  # e6: VTG without checksum; e13: a '$' byte in UBX binary
        "unsupported": 6,  # 2 TXT + 4 GSV
    }
    assert core.mapper.time_backwards == 1
    assert len(frames) == core.stats.good_total + core.stats.rejected_total
    # junk: e2 '$$' (1), e12 UBX (5 + NUL + 32), e13 UBX prefix (3), 256 binary bytes
    assert core.assembler.junk_bytes == 1 + 37 + 3 + 256
    fixes = [o for o in outs if isinstance(o, gnss.GnssFix)]
    assert core.stats.long_sentences == 1
    assert len(fixes) == 17
    assert [f.source for f in fixes].count("RMC") == 1  # e7
    assert [f.status for f in fixes[:2]] == [gnss.STATUS_NO_FIX] * 2
    assert all(f.latitude is None and f.longitude is None for f in fixes[:2])
    good = fixes[2:]
    assert all(f.status == gnss.STATUS_FIX and f.service == gnss.TALKER_SERVICE["GN"] for f in good)
    assert all(f.latitude == pytest.approx(36 + 51.38706 / 60, abs=1e-9) for f in good)
    # (e8's 88-character GGA carries the start longitude, zero-padded)
    lons = [f.longitude for f in good[:6] + good[7:]]
    assert lons == sorted(lons) and lons[-1] > lons[0]  # sailing East
    assert all(f.altitude == pytest.approx(-45.6) for f in good if f.source == "GGA")
    # GST follows GGA in an epoch: the first fix (after two void GSTs) has the HDOP
    # covariance, every later one the previous epoch's GST (0.2 s earlier)
    assert good[0].covariance_type == gnss.COV_APPROXIMATED
    assert good[0].covariance[0] == pytest.approx((0.8 * gnss.GnssConfig().uere_gps) ** 2)
    assert all(f.covariance_type == gnss.COV_DIAGONAL_KNOWN for f in good[1:])
    assert good[1].covariance[0] == pytest.approx(0.78**2)
    # midnight: fix at 00:00:00.00 of 1 Jan 2024 (the LF-only epoch)
    midnight = dt.datetime(2024, 1, 1, tzinfo=dt.UTC).timestamp()
    utcs = [f.utc for f in good]
    assert midnight in [pytest.approx(u) for u in utcs]
    assert all(b > a for a, b in zip(utcs, utcs[1:], strict=False))  # monotonic across midnight
    assert core.mapper.clock.rollovers == 1
    times = [o for o in outs if isinstance(o, gnss.GnssTime)]
    assert [t.source for t in times] == ["ZDA"] * 4
    assert times[-1].utc == pytest.approx(midnight + 1.0)
    vels = [o for o in outs if isinstance(o, gnss.GnssVelocity)]
    assert len(vels) == 14  # 16 RMC minus the two void ones
    assert all(v.east == pytest.approx(1.0, abs=1e-3) and abs(v.north) < 1e-9 for v in vels)


def test_gnss_capture_with_missing_checksums_accepted():
    core = gnss_core(replace(gnss.GnssConfig(), accept_missing_checksum=True))
    run("gnss_receiver.log", core)
    r = rejected(core)
    assert "no_checksum" not in r
    assert r["unparsable"] == 1  # the '$' byte in the UBX binary is not a sentence
    assert core.stats.good["VTG"] == 16


def test_compass_capture():
    cfg = compass.CompassConfig()
    core = DriverCore(compass.CompassMapper(cfg), compass.SUPPORTED, cfg)
    frames, outs = run("compass_fluxgate.log", core)
    assert rejected(core) == {"bad_checksum": 1, "no_checksum": 1}  # e9, e13
    assert core.stats.no_data == {"HDG": 1}  # e11
    assert len(frames) == core.stats.good_total + core.stats.rejected_total
    # all fed at one receive time: HDT wins every epoch; 18 HDT of 20 are valid + HEHDT
    assert [h.source for h in outs] == ["HDT"] * 19
    expected = [(350.0 + 0.3 * k) % 360.0 for k in range(20) if k not in (9, 13)] + [1.5]
    assert [h.true_heading_deg for h in outs] == pytest.approx(expected, abs=1e-9)
    assert outs[0].yaw == pytest.approx(math.radians(100.0))  # 350 deg true = ENU +100 deg
    assert outs[0].yaw_rate is None  # no ROT seen yet
    assert all(h.yaw_rate == pytest.approx(-math.radians(3.0)) for h in outs[1:])


def test_compass_capture_hdg_when_hdt_is_not_used():
    cfg = replace(compass.CompassConfig(), heading_source="HDG")
    core = DriverCore(compass.CompassMapper(cfg), compass.SUPPORTED, cfg)
    _, outs = run("compass_fluxgate.log", core)
    assert all(h.source == "HDG" for h in outs) and len(outs) == 19  # e11 has no heading
    expected = [(350.0 + 0.3 * k) % 360.0 for k in range(20) if k != 11]
    got = [h.true_heading_deg for h in outs]
    assert all(abs((g - e + 180) % 360 - 180) < 0.051 for g, e in zip(got, expected, strict=True))


@pytest.mark.parametrize("seed", [None, 7])
def test_imu_capture(seed):
    cfg = imu.ImuConfig()
    core = DriverCore(imu.ImuMapper(cfg), imu.SUPPORTED, cfg)
    frames, outs = run("imu_vn100.log", core, seed)
    # e4 cut mid-line and e20 '*XX': no checksum; e12 letter O: bad checksum; e8 glued
    assert rejected(core) == {"no_checksum": 2, "bad_checksum": 1}
    assert len(outs) == 25 - 3 + 1
    assert all(s.linear_acceleration == pytest.approx((0.257, 0.342, 9.797)) for s in outs)
    assert all(s.rpy[1] == pytest.approx(math.radians(1.5)) for s in outs)  # nose 1.5 down
    assert outs[0].rpy[2] == pytest.approx(math.radians(80.0))  # yaw 10 deg true


def test_imu_capture_default_nmea_length_rejects_vnymr():
    cfg = replace(imu.ImuConfig(), max_line_length=80)
    core = DriverCore(imu.ImuMapper(cfg), imu.SUPPORTED, cfg)
    _, outs = run("imu_vn100.log", core)
    assert outs == [] and core.stats.rejected[Reject.TOO_LONG] >= 20


def test_pashr_capture():
    cfg = imu.ImuConfig()
    core = DriverCore(imu.ImuMapper(cfg), imu.SUPPORTED, cfg)
    _, outs = run("imu_pashr.log", core)
    assert len(outs) == 5 and rejected(core) == {"unparsable": 1}
    assert core.stats.no_data == {"PASHR": 1}
    assert [s.rpy[2] for s in outs] == pytest.approx(
        [math.radians(-0.01 * k) for k in range(5)], abs=1e-9
    )


def test_sonar_capture():
    cfg = sonar.SonarConfig()
    core = DriverCore(sonar.SonarMapper(cfg, "center", 0.3), sonar.SUPPORTED, cfg)
    frames, outs = run("sonar_center.log", core, seed=5)
    assert rejected(core) == {"no_checksum": 1, "bad_checksum": 1}  # e9 DBT, e11 DPT
    assert core.stats.no_data == {"DBT": 2, "DPT": 2}  # e6, e7: bottom lost
    assert core.assembler.junk_bytes == 1  # e3 '$$'
    depths = [o for o in outs if isinstance(o, sonar.Depth)]
    temps = [o for o in outs if isinstance(o, sonar.WaterTemperature)]
    assert [t.celsius for t in temps] == pytest.approx([19.8] * 3)
    # one depth per ping from DPT; also DBT on the very first ping (before any DPT was
    # seen); none at e11 (DPT corrupted; its DBT is skipped: DPT was seen 0 s before)
    by_source = Counter(d.source for d in depths)
    assert by_source == {"DPT": 12, "DBT": 1}
    expected = {round(6.20 + 0.05 * k + 0.3, 4) for k in range(15) if k not in (6, 7, 11)}
    assert {round(d.depth, 4) for d in depths} == expected
