"""NMEA 0183 and VectorNav $VNYMR sentence generators for the simulated devices (pure).

Design notes: ``docs/design/sim.md``, section ``morvarid_sim.sentences``.
"""

from __future__ import annotations

import datetime as _dt
import math

import pynmea2

CRLF = "\r\n"
KNOTS_PER_MS = 3600.0 / 1852.0
FEET_PER_M = 1.0 / 0.3048
FATHOMS_PER_M = 1.0 / 1.8288


def enu_yaw_to_heading_deg(psi: float) -> float:
    """ENU yaw (rad, 0 = East, CCW) -> true heading (deg, 0 = North, CW) in [0, 360)."""
    h = (90.0 - math.degrees(psi)) % 360.0
    return 0.0 if h >= 360.0 else h


def _deg1(angle_deg: float) -> str:
    """An angle in [0, 360) with one decimal (359.96 -> '0.0', never '360.0')."""
    return f"{round(angle_deg % 360.0, 1) % 360.0:.1f}"


def _render(msg: pynmea2.NMEASentence) -> str:
    return str(msg) + CRLF


def fmt_lat(lat: float) -> tuple[str, str]:
    """Latitude (deg) -> ('ddmm.mmmmm', 'N'|'S'), rounded in integer 1e-5 minutes."""
    m = round(abs(lat) * 60.0 * 1e5)
    deg, rem = divmod(m, 6_000_000)
    return f"{deg:02d}{rem // 100_000:02d}.{rem % 100_000:05d}", ("N" if lat >= 0 else "S")


def fmt_lon(lon: float) -> tuple[str, str]:
    """Longitude (deg) -> ('dddmm.mmmmm', 'E'|'W')."""
    m = round(abs(lon) * 60.0 * 1e5)
    deg, rem = divmod(m, 6_000_000)
    return f"{deg:03d}{rem // 100_000:02d}.{rem % 100_000:05d}", ("E" if lon >= 0 else "W")


def fmt_time(utc: float) -> str:
    """UTC seconds since the epoch -> 'hhmmss.ss' (time of day)."""
    cs = round(utc * 100.0) % (86400 * 100)
    s, c = divmod(cs, 100)
    h, rem = divmod(s, 3600)
    mi, se = divmod(rem, 60)
    return f"{h:02d}{mi:02d}{se:02d}.{c:02d}"


def fmt_date(utc: float) -> str:
    """UTC seconds since the epoch -> 'ddmmyy' (of the same rounded instant as fmt_time)."""
    d = _dt.datetime.fromtimestamp(round(utc * 100.0) // 100, tz=_dt.UTC)
    return d.strftime("%d%m%y")


def _var(variation_deg: float) -> tuple[str, str]:
    return f"{abs(variation_deg):.1f}", ("E" if variation_deg >= 0 else "W")


def gga(
    utc: float,
    lat: float,
    lon: float,
    alt: float,
    quality: int = 1,
    num_sats: int = 10,
    hdop: float = 0.9,
    geo_sep: float = 0.0,
) -> str:
    la, ns = fmt_lat(lat)
    lo, ew = fmt_lon(lon)
    fields = (
        fmt_time(utc),
        la,
        ns,
        lo,
        ew,
        str(int(quality)),
        f"{int(num_sats):02d}",
        f"{hdop:.1f}",
        f"{alt:.2f}",
        "M",
        f"{geo_sep:.1f}",
        "M",
        "",
        "",
    )
    return _render(pynmea2.GGA("GP", "GGA", fields))


def gga_nofix(utc: float) -> str:
    """GGA of a receiver with no fix: quality 0 and empty position fields."""
    fields = (fmt_time(utc), "", "", "", "", "0", "00", "", "", "M", "", "M", "", "")
    return _render(pynmea2.GGA("GP", "GGA", fields))


def rmc(
    utc: float, lat: float, lon: float, sog: float, cog_deg: float, variation_deg: float
) -> str:
    """RMC, status A, mode A; ``sog`` m/s (written in knots), ``cog_deg`` true."""
    la, ns = fmt_lat(lat)
    lo, ew = fmt_lon(lon)
    var, var_dir = _var(variation_deg)
    fields = (
        fmt_time(utc),
        "A",
        la,
        ns,
        lo,
        ew,
        f"{sog * KNOTS_PER_MS:.2f}",
        _deg1(cog_deg),
        fmt_date(utc),
        var,
        var_dir,
        "A",
    )
    return _render(pynmea2.RMC("GP", "RMC", fields))


def rmc_nofix(utc: float) -> str:
    fields = (fmt_time(utc), "V", "", "", "", "", "", "", fmt_date(utc), "", "", "N")
    return _render(pynmea2.RMC("GP", "RMC", fields))


def vtg(cog_deg: float, variation_deg: float, sog: float) -> str:
    fields = (
        _deg1(cog_deg),
        "T",
        _deg1(cog_deg - variation_deg),
        "M",
        f"{sog * KNOTS_PER_MS:.2f}",
        "N",
        f"{sog * 3.6:.2f}",
        "K",
        "A",
    )
    return _render(pynmea2.VTG("GP", "VTG", fields))


def vtg_nofix() -> str:
    return _render(pynmea2.VTG("GP", "VTG", ("", "T", "", "M", "", "N", "", "K", "N")))


def gst(utc: float, sd_lat: float, sd_lon: float, sd_alt: float, rms: float | None = None) -> str:
    """GST: the error model's 1-sigma per axis (m); major/minor = the larger/smaller."""
    if rms is None:
        rms = math.hypot(sd_lat, sd_lon)
    fields = (
        fmt_time(utc),
        f"{rms:.2f}",
        f"{max(sd_lat, sd_lon):.2f}",
        f"{min(sd_lat, sd_lon):.2f}",
        "0.0",
        f"{sd_lat:.2f}",
        f"{sd_lon:.2f}",
        f"{sd_alt:.2f}",
    )
    return _render(pynmea2.GST("GP", "GST", fields))


def hdt(heading_deg: float) -> str:
    return _render(pynmea2.HDT("HC", "HDT", (_deg1(heading_deg), "T")))


def hdg(magnetic_heading_deg: float, variation_deg: float, deviation_deg: float = 0.0) -> str:
    var, var_dir = _var(variation_deg)
    dev, dev_dir = _var(deviation_deg)
    fields = (_deg1(magnetic_heading_deg), dev, dev_dir, var, var_dir)
    return _render(pynmea2.HDG("HC", "HDG", fields))


def dbt(depth_below_transducer: float) -> str:
    d = depth_below_transducer
    fields = (
        f"{d * FEET_PER_M:.1f}",
        "f",
        f"{d:.2f}",
        "M",
        f"{d * FATHOMS_PER_M:.1f}",
        "F",
    )
    return _render(pynmea2.DBT("SD", "DBT", fields))


def dpt(depth_below_transducer: float, offset: float, max_range: float) -> str:
    """DPT: depth below the transducer, offset + to the waterline (so depth + offset is
    the water depth below the surface), and the range scale in use (m)."""
    fields = (f"{depth_below_transducer:.2f}", f"{offset:.2f}", f"{max_range:.1f}")
    return _render(pynmea2.DPT("SD", "DPT", fields))


def dbt_nodepth() -> str:
    return _render(pynmea2.DBT("SD", "DBT", ("", "f", "", "M", "", "F")))


def dpt_nodepth(offset: float, max_range: float) -> str:
    return _render(pynmea2.DPT("SD", "DPT", ("", f"{offset:.2f}", f"{max_range:.1f}")))


def mtw(temp_c: float) -> str:
    return _render(pynmea2.MTW("SD", "MTW", (f"{temp_c:.1f}", "C")))


def vnymr(
    yaw: float,
    pitch: float,
    roll: float,
    mag: tuple[float, float, float],
    accel: tuple[float, float, float],
    gyro: tuple[float, float, float],
) -> str:
    """VectorNav $VNYMR (docs/interfaces.md): degrees NED/FRD, gauss, m/s^2, rad/s (FRD).

    Hand formatted (pynmea2 has no VectorNav sentence types) with the documented widths
    ``%+08.3f`` (angles), ``%+07.4f`` (mag), ``%+07.3f`` (accel), ``%+08.5f`` (gyro).
    """
    body = "VNYMR," + ",".join(
        [f"{yaw:+08.3f}", f"{pitch:+08.3f}", f"{roll:+08.3f}"]
        + [f"{m:+07.4f}" for m in mag]
        + [f"{a:+07.3f}" for a in accel]
        + [f"{g:+08.5f}" for g in gyro]
    )
    return f"${body}*{checksum(body):02X}{CRLF}"


def checksum(body: str) -> int:
    """NMEA checksum: XOR of the characters between '$' and '*' (pynmea2's)."""
    return pynmea2.NMEASentence.checksum(body)


_REPLACEMENTS = "0123456789ABCDEFGHJKLMNPQRSTUVWXYZ"


def corrupt(sentence: str, rng) -> str:
    """One character of the body replaced by another: the checksum no longer matches.

    ``rng`` is a numpy Generator (seeded by the caller). The '$', the '*hh' and the CR LF
    are kept, so the line still frames as a sentence and fails only on its checksum.
    """
    star = sentence.rfind("*")
    if star < 2:
        return sentence
    i = int(rng.integers(1, star))
    old = sentence[i]
    choices = [c for c in _REPLACEMENTS if c != old]
    new = choices[int(rng.integers(0, len(choices)))]
    return sentence[:i] + new + sentence[i + 1 :]


def truncate(sentence: str, rng) -> str:
    """The sentence cut at a random point before its checksum (bytes lost), then CR LF."""
    body_end = sentence.rfind("*")
    if body_end < 2:
        return sentence
    cut = int(rng.integers(1, body_end))
    return sentence[:cut] + CRLF
