"""GNSS receiver sentences -> fix, ENU velocity and UTC time (no rclpy).

Sentences used (any talker): GGA, RMC and GLL (fix), GST (error statistics -> fix
covariance), GSA (HDOP for RMC/GLL fixes), RMC and VTG (velocity over ground; RMC
preferred), ZDA, RMC and GGA (UTC time; ZDA preferred, GGA only once a date is known
from ZDA/RMC).

Design notes: ``docs/design/drivers.md``, section ``morvarid_drivers.gnss``.
"""

from __future__ import annotations

import datetime as _dt
import math
from dataclasses import dataclass

from morvarid_common.config import param

from .core import UNKNOWN_VARIANCE, LinkConfig, Preference
from .nmea import (
    NoData,
    Reject,
    Rejected,
    Sentence,
    latlon,
    nmea_date,
    opt_float,
    opt_int,
    time_of_day,
)

KNOT = 1852.0 / 3600.0  # m/s
DAY = 86400.0
_EPOCH_ORDINAL = _dt.date(1970, 1, 1).toordinal()

# sensor_msgs/NavSatStatus and NavSatFix constants (kept here so this stays rclpy-free)
STATUS_NO_FIX, STATUS_FIX, STATUS_SBAS_FIX, STATUS_GBAS_FIX = -1, 0, 1, 2
SERVICE_GPS, SERVICE_GLONASS, SERVICE_COMPASS, SERVICE_GALILEO = 1, 2, 4, 8
COV_UNKNOWN, COV_APPROXIMATED, COV_DIAGONAL_KNOWN, COV_KNOWN = 0, 1, 2, 3

QUALITY_STATUS = {
    1: STATUS_FIX,
    2: STATUS_SBAS_FIX,
    3: STATUS_FIX,
    4: STATUS_GBAS_FIX,
    5: STATUS_GBAS_FIX,
    9: STATUS_SBAS_FIX,
}
TALKER_SERVICE = {
    "GP": SERVICE_GPS,
    "GL": SERVICE_GLONASS,
    "GA": SERVICE_GALILEO,
    "GB": SERVICE_COMPASS,
    "BD": SERVICE_COMPASS,
    "GN": SERVICE_GPS | SERVICE_GLONASS | SERVICE_GALILEO | SERVICE_COMPASS,
}
# GGA quality indicator -> the name the diagnostics (and the launcher's status line) show
QUALITY_NAME = {
    0: "invalid",
    1: "GPS",
    2: "DGPS",
    3: "PPS",
    4: "RTK fixed",
    5: "RTK float",
    6: "dead reckoning",
    7: "manual",
    8: "simulator",
    9: "SBAS",
}
# GLL/RMC/VTG FAA mode indicator -> the GGA quality it corresponds to
MODE_QUALITY = {"A": 1, "D": 2, "P": 3, "R": 4, "F": 5, "E": 6, "M": 7, "S": 8}

SUPPORTED = ("GGA", "GLL", "GST", "GSA", "RMC", "VTG", "ZDA")


@dataclass(frozen=True)
class GnssConfig(LinkConfig):
    """gnss_node parameters."""

    port: str = param("/dev/ttyUSB0", "serial device, pty or pyserial URL (socket://...)")
    baud: int = param(38400, "serial baud rate (ignored by ptys and socket:// URLs)")
    frame_id: str = param("gnss_link", "frame_id of gnss/fix and gnss/vel")
    stale_timeout: float = param(1.0, "s without good data before diagnostics WARN")
    lost_timeout: float = param(5.0, "s without a good sentence before diagnostics ERROR")
    uere_gps: float = param(1.5, "m: horizontal sigma per axis per unit HDOP, quality 1 (GPS)")
    uere_dgps: float = param(0.7, "m per unit HDOP, quality 2 (DGPS)")
    uere_pps: float = param(1.5, "m per unit HDOP, quality 3 (PPS)")
    uere_rtk_fixed: float = param(0.03, "m per unit HDOP, quality 4 (RTK fixed)")
    uere_rtk_float: float = param(0.3, "m per unit HDOP, quality 5 (RTK float)")
    uere_sbas: float = param(0.8, "m per unit HDOP, quality 9 (SBAS/WAAS)")
    vertical_factor: float = param(2.0, "vertical sigma / horizontal sigma for HDOP covariances")
    gst_max_age: float = param(1.5, "s: a GST this close in UTC time to a fix gives its covariance")
    gll_fallback_after: float = param(
        2.0, "s: RMC/GLL wait for the epoch's GGA while a late-GGA receiver's last one is younger"
    )
    velocity_sigma: float = param(0.1, "m/s: sigma of each horizontal velocity component")
    velocity_source: str = param("auto", "auto (RMC, else VTG), RMC or VTG")
    time_source: str = param("auto", "auto (ZDA, else RMC, else GGA), ZDA, RMC or GGA")
    time_ref_source: str = param("gnss", "source string of gnss/time_reference")
    max_time_backwards: int = param(
        2,
        "consecutive backward-stamped sentences (of any types) after which a new time base "
        "is accepted",
    )

    def validate(self) -> None:
        super().validate()
        if not self.port:
            raise ValueError("port must not be empty")
        for name in ("uere_gps", "uere_dgps", "uere_pps", "uere_rtk_fixed", "uere_rtk_float"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0")
        if not self.uere_sbas > 0 or not self.vertical_factor > 0:
            raise ValueError("uere_sbas and vertical_factor must be > 0")
        if not self.velocity_sigma > 0:
            raise ValueError("velocity_sigma must be > 0")
        if self.gst_max_age < 0 or self.gll_fallback_after <= 0:
            raise ValueError("gst_max_age must be >= 0 and gll_fallback_after > 0")
        if self.max_time_backwards < 1:
            raise ValueError("max_time_backwards must be >= 1")
        if self.velocity_source.upper() not in ("AUTO", "RMC", "VTG"):
            raise ValueError("velocity_source must be auto, RMC or VTG")
        if self.time_source.upper() not in ("AUTO", "ZDA", "RMC", "GGA"):
            raise ValueError("time_source must be auto, ZDA, RMC or GGA")

    def uere(self, quality: int) -> float | None:
        return {
            1: self.uere_gps,
            2: self.uere_dgps,
            3: self.uere_pps,
            4: self.uere_rtk_fixed,
            5: self.uere_rtk_float,
            9: self.uere_sbas,
        }.get(quality)


@dataclass(frozen=True, slots=True)
class GnssFix:
    """A position fix. None = no data (NaN in the message)."""

    latitude: float | None  # deg
    longitude: float | None  # deg
    altitude: float | None  # m above the WGS 84 ellipsoid (or MSL, see module doc)
    status: int
    service: int
    covariance: tuple  # 9 floats, ENU, m^2
    covariance_type: int
    quality: int | None
    num_sats: int | None
    hdop: float | None
    utc: float | None  # POSIX seconds, when the date is known
    source: str  # "GGA", "RMC" or "GLL"

    @property
    def has_data(self) -> bool:
        return self.status >= STATUS_FIX


@dataclass(frozen=True, slots=True)
class GnssVelocity:
    """Velocity over ground in ENU (m/s) with per-axis variance."""

    east: float
    north: float
    speed: float  # m/s
    course: float | None  # rad, true, clockwise from North (None when not moving)
    variance: float  # m^2/s^2 per horizontal axis
    source: str

    has_data = True


@dataclass(frozen=True, slots=True)
class GnssTime:
    utc: float  # POSIX seconds
    source: str

    has_data = True


def posix_seconds(date: _dt.date, tod: float) -> float:
    return (date.toordinal() - _EPOCH_ORDINAL) * DAY + tod


def tod_difference(tod: float, prev: float) -> float:
    """tod - prev wrapped into [-12 h, 12 h): positive across a midnight roll-over."""
    return (tod - prev + DAY / 2) % DAY - DAY / 2


class UtcClock:
    """Date bookkeeping for time-of-day-only sentences (GGA, GLL, GST).

    ``set_date(date, tod)`` from ZDA/RMC; ``resolve(tod)`` gives POSIX seconds, rolling
    the date forward when the time of day wrapped past midnight since the last one
    (``rollovers`` counts it), and taking the previous date for a late sentence from
    before midnight.
    """

    def __init__(self):
        self.date: _dt.date | None = None
        self.last_tod: float | None = None
        self.rollovers = 0

    def set_date(self, date: _dt.date, tod: float) -> float:
        self.date = date
        self.last_tod = tod
        return posix_seconds(date, tod)

    def resolve(self, tod: float | None) -> float | None:
        if tod is None or self.date is None:
            return None
        if self.last_tod is None:
            self.last_tod = tod
            return posix_seconds(self.date, tod)
        d = tod_difference(tod, self.last_tod)
        if d >= 0:
            if tod < self.last_tod:  # wrapped forward past midnight
                self.date = self.date + _dt.timedelta(days=1)
                self.rollovers += 1
            self.last_tod = tod
            return posix_seconds(self.date, tod)
        # older than the last one (late sentence): keep the state
        date = self.date - _dt.timedelta(days=1) if tod > self.last_tod else self.date
        return posix_seconds(date, tod)

    def reset(self) -> None:
        self.date = None
        self.last_tod = None


class _TimeHistory:
    """Check that sentence time advances, per type (see module doc).

    The count of consecutive backward-stamped sentences is shared by all the types: a
    receiver whose clock jumps back shows it in every time-tagged type at once, and
    after ``max_backwards`` of them (of any types) its new time base is accepted for
    all; a single repeated sentence stays stale.
    """

    def __init__(self, max_backwards: int):
        self.max_backwards = max_backwards
        self._last: dict[str, tuple[float, str]] = {}
        self._behind = 0
        self.backwards = 0
        self.resets = 0
        self.duplicates = 0

    def check(self, kind: str, tod: float | None, text: str) -> None:
        if tod is None:
            return
        prev = self._last.get(kind)
        if prev is not None:
            d = tod_difference(tod, prev[0])
            if d == 0.0 and text == prev[1]:
                self.duplicates += 1
                raise Rejected(Reject.STALE, f"{kind} repeats the previous sentence")
            if d < 0.0:
                self.backwards += 1
                self._behind += 1
                if self._behind < self.max_backwards:
                    raise Rejected(Reject.STALE, f"{kind} time went back {-d:.3f} s")
                self.resets += 1
                self._last.clear()  # the new time base, for every type
        self._behind = 0
        self._last[kind] = (tod, text)

    def reset(self) -> None:
        self._last.clear()
        self._behind = 0


@dataclass
class _Gst:
    tod: float | None
    t: float
    lat: float | None
    lon: float | None
    alt: float | None
    major: float | None
    minor: float | None
    orientation: float | None


def fix_diagnostics(fix: GnssFix | None) -> dict:
    """The latest fix's quality for the diagnostics: ``fix_quality`` (the GGA indicator
    and its name, e.g. "4 RTK fixed", or "no fix"), ``satellites`` and ``hdop``."""
    if fix is None:
        return {"fix_quality": "none yet", "satellites": "-", "hdop": "-"}
    if fix.latitude is None or fix.longitude is None or fix.quality is None:
        quality = "no fix"
    else:
        quality = f"{fix.quality} {QUALITY_NAME.get(fix.quality, 'unknown')}"
    return {
        "fix_quality": quality,
        "satellites": "-" if fix.num_sats is None else fix.num_sats,
        "hdop": "-" if fix.hdop is None else f"{fix.hdop:.1f}",
    }


class GnssMapper:
    """Stateful GNSS sentence mapper: ``handle(sentence, t)`` -> [GnssFix | GnssVelocity |
    GnssTime]; see the module doc for the rules."""

    def __init__(self, cfg: GnssConfig):
        self.cfg = cfg
        self.clock = UtcClock()
        self.history = _TimeHistory(cfg.max_time_backwards)
        self.velocity_pref = Preference(("RMC", "VTG"), cfg.source_timeout, cfg.velocity_source)
        self.time_pref = Preference(("ZDA", "RMC", "GGA"), cfg.source_timeout, cfg.time_source)
        self._gst: _Gst | None = None
        self._last_gga_t: float | None = None  # receive time of the last valid GGA fix
        self._any_gga_t: float | None = None  # receive time of the last GGA
        self._fix_tod: float | None = None  # epoch (time of day) of the last valid fix
        self._fix_src = ""
        self._gga_late = False  # this receiver sends GGA after RMC/GLL in an epoch
        self.fix_same_epoch = 0
        self._gsa_hdop: tuple[float, float] | None = None  # (hdop, t)
        self.last_fix: GnssFix | None = None  # the latest fix, for the diagnostics
        self._handlers = {
            "GGA": self._gga,
            "GLL": self._gll,
            "GST": self._gst_sentence,
            "GSA": self._gsa,
            "RMC": self._rmc,
            "VTG": self._vtg,
            "ZDA": self._zda,
        }

    @property
    def time_backwards(self) -> int:
        return self.history.backwards

    def reset(self) -> None:
        self.history.reset()
        self.clock.reset()
        self._gst = None

    def diagnostics(self) -> dict:
        return {
            "time_backwards": self.history.backwards,
            "time_resets": self.history.resets,
            "repeated_sentences": self.history.duplicates,
            "date_rollovers": self.clock.rollovers,
            "fix_same_epoch": self.fix_same_epoch,
            **fix_diagnostics(self.last_fix),
        }

    def handle(self, s: Sentence, t: float) -> list:
        return self._handlers[s.kind](s, t)

    # ---- position ---------------------------------------------------------------

    def _gga(self, s: Sentence, t: float) -> list:
        tod = time_of_day(s.get("timestamp"))
        lat = latlon(s.get("lat"), s.get("lat_dir"), True)
        lon = latlon(s.get("lon"), s.get("lon_dir"), False)
        quality = opt_int(s.get("gps_qual"))
        nsat = opt_int(s.get("num_sats"))
        hdop = opt_float(s.get("horizontal_dil"))
        alt = opt_float(s.get("altitude"))
        sep = opt_float(s.get("geo_sep"))
        if hdop is not None and hdop < 0:
            raise ValueError(f"negative HDOP {hdop}")
        return self.gga_values(s.talker, s.text, tod, lat, lon, quality, nsat, hdop, alt, sep, t)

    def gga_values(self, talker, text, tod, lat, lon, quality, nsat, hdop, alt, sep, t) -> list:
        """``_gga`` once its fields are read (shared with the ingest's fast parser)."""
        self.history.check("GGA", tod, text)
        self._any_gga_t = t
        utc = self.clock.resolve(tod)
        out: list = []
        if utc is not None and self.time_pref.use("GGA", t):
            out.append(GnssTime(utc, "GGA"))
        if alt is not None and sep is not None:
            alt = alt + sep
        valid = lat is not None and lon is not None and quality in QUALITY_STATUS
        if self._epoch_taken(tod, "GGA"):
            if valid:
                self._gga_late = True
                self.fix_same_epoch += 1
            return out
        if valid:
            self._last_gga_t = t
            self._fix_tod, self._fix_src = tod, "GGA"
        out.append(self._fix(talker, "GGA", lat, lon, alt, quality, nsat, hdop, tod, utc, t))
        return out

    def _epoch_taken(self, tod: float | None, source: str) -> bool:
        """True when another sentence type gave a valid fix for epoch ``tod`` (the same
        type again with new content is a receiver with a coarse time: a new fix)."""
        return (
            tod is not None
            and self._fix_tod is not None
            and self._fix_src != source
            and abs(tod_difference(tod, self._fix_tod)) < 1e-3
        )

    def _fallback_fix(self, talker, source, lat, lon, mode, tod, utc, t) -> list:
        """An RMC/GLL fix with status A (see the module doc), or nothing."""
        if lat is None or lon is None or self._epoch_taken(tod, source):
            if lat is not None and lon is not None:
                self.fix_same_epoch += 1
            return []
        if (
            self._gga_late
            and self._last_gga_t is not None
            and 0.0 <= t - self._last_gga_t <= self.cfg.gll_fallback_after
        ):
            return []  # this receiver's GGA for the epoch is still to come
        self._fix_tod, self._fix_src = tod, source
        hdop = None
        if self._gsa_hdop is not None and 0.0 <= t - self._gsa_hdop[1] <= self.cfg.source_timeout:
            hdop = self._gsa_hdop[0]
        quality = MODE_QUALITY.get(mode, 1)
        return [self._fix(talker, source, lat, lon, None, quality, None, hdop, tod, utc, t)]

    def _gll(self, s: Sentence, t: float) -> list:
        lat = latlon(s.get("lat"), s.get("lat_dir"), True)
        lon = latlon(s.get("lon"), s.get("lon_dir"), False)
        tod = time_of_day(s.get("timestamp"))
        status = (s.get("status") or "").upper()
        mode = (s.get("faa_mode") or "").upper()
        self.history.check("GLL", tod, s.text)
        utc = self.clock.resolve(tod)
        if status != "A" or mode == "N":
            if self._any_gga_t is not None and 0.0 <= t - self._any_gga_t <= (
                self.cfg.gll_fallback_after
            ):
                return []  # GGA is present: it says whether there is a fix
            if self._epoch_taken(tod, "GLL"):
                return []
            return [self._fix(s.talker, "GLL", lat, lon, None, 0, None, None, tod, utc, t)]
        return self._fallback_fix(s.talker, "GLL", lat, lon, mode, tod, utc, t)

    def _fix(self, talker, source, lat, lon, alt, quality, nsat, hdop, tod, utc, t) -> GnssFix:
        status = QUALITY_STATUS.get(quality, STATUS_NO_FIX) if quality is not None else -1
        if lat is None or lon is None:
            status = STATUS_NO_FIX
        service = TALKER_SERVICE.get(talker, SERVICE_GPS)
        cov, cov_type = (0.0,) * 9, COV_UNKNOWN
        if status >= STATUS_FIX:
            cov, cov_type = self._covariance(quality, hdop, tod, t)
        fix = GnssFix(
            lat, lon, alt, status, service, cov, cov_type, quality, nsat, hdop, utc, source
        )
        self.last_fix = fix
        return fix

    def _covariance(self, quality, hdop, tod, t):
        g = self._gst
        recent = False
        if g is not None:
            if tod is not None and g.tod is not None:
                recent = abs(tod_difference(tod, g.tod)) <= self.cfg.gst_max_age
            else:
                recent = 0.0 <= t - g.t <= self.cfg.gst_max_age
        vf = self.cfg.vertical_factor
        if recent and g.lat is not None and g.lon is not None:
            alt = g.alt if g.alt is not None else vf * max(g.lat, g.lon)
            return (g.lon**2, 0.0, 0.0, 0.0, g.lat**2, 0.0, 0.0, 0.0, alt**2), (
                COV_DIAGONAL_KNOWN if g.alt is not None else COV_APPROXIMATED
            )
        if recent and None not in (g.major, g.minor, g.orientation):
            th = math.radians(g.orientation)
            ue, un = math.sin(th), math.cos(th)  # major axis direction in ENU
            a2, b2 = g.major**2, g.minor**2
            cee = a2 * ue * ue + b2 * un * un
            cnn = a2 * un * un + b2 * ue * ue
            cen = (a2 - b2) * ue * un
            alt = g.alt if g.alt is not None else vf * g.major
            return (cee, cen, 0.0, cen, cnn, 0.0, 0.0, 0.0, alt**2), COV_KNOWN
        uere = self.cfg.uere(quality) if quality is not None else None
        if hdop is not None and uere is not None:
            h = (hdop * uere) ** 2
            return (h, 0.0, 0.0, 0.0, h, 0.0, 0.0, 0.0, vf * vf * h), COV_APPROXIMATED
        return (0.0,) * 9, COV_UNKNOWN

    def _gst_sentence(self, s: Sentence, t: float) -> list:
        vals = [
            opt_float(s.get(n))
            for n in (
                "std_dev_latitude",
                "std_dev_longitude",
                "std_dev_altitude",
                "std_dev_major",
                "std_dev_minor",
                "orientation",
            )
        ]
        if any(v is not None and v < 0 for v in vals[:5]):
            raise ValueError("negative standard deviation in GST")
        tod = time_of_day(s.get("timestamp"))
        if all(v is None for v in vals[:5]):
            raise NoData("GST without standard deviations")
        self._gst = _Gst(tod, t, *vals)
        return []

    def _gsa(self, s: Sentence, t: float) -> list:
        # pynmea2's GSA has pdop/hdop/vdop after the 12 satellite ids
        hdop = opt_float(s.get("hdop"))
        if hdop is None:
            raise NoData("GSA without HDOP")
        self._gsa_hdop = (hdop, t)
        return []

    # ---- velocity and time --------------------------------------------------------

    def _rmc(self, s: Sentence, t: float) -> list:
        tod = time_of_day(s.get("timestamp"))
        date = nmea_date(s.get("datestamp"))
        status = (s.get("status") or "").upper()
        mode = (s.get("mode_indicator") or "").upper()
        sog = opt_float(s.get("spd_over_grnd"))
        cog = opt_float(s.get("true_course"))
        self.history.check("RMC", tod, s.text)
        if status != "A" or mode == "N":
            raise NoData(f"RMC status {status or 'empty'}")
        lat = latlon(s.get("lat"), s.get("lat_dir"), True)
        lon = latlon(s.get("lon"), s.get("lon_dir"), False)
        return self.rmc_values(s.talker, tod, date, mode, sog, cog, lat, lon, t)

    def rmc_values(self, talker, tod, date, mode, sog, cog, lat, lon, t) -> list:
        """``_rmc`` after its time check and status A (shared with the ingest's fast
        parser)."""
        out: list = []
        v = self._velocity("RMC", sog, cog, KNOT)
        if (date is None or tod is None) and v is None and lat is None:
            raise NoData("RMC without time, position or velocity")
        utc = None
        if date is not None and tod is not None:
            utc = self.clock.set_date(date, tod)
            if self.time_pref.use("RMC", t):
                out.append(GnssTime(utc, "RMC"))
        elif tod is not None:
            utc = self.clock.resolve(tod)
        out += self._fallback_fix(talker, "RMC", lat, lon, mode, tod, utc, t)
        if v is not None and self.velocity_pref.use("RMC", t):
            out.append(v)
        return out

    def _vtg(self, s: Sentence, t: float) -> list:
        f = s.fields
        if len(f) >= 4 and (s.at(1) or "").upper() not in ("T", ""):
            # pre-NMEA-2.3 layout without unit letters: track, mag track, knots, km/h
            cog, kmh, kts = opt_float(s.at(0)), opt_float(s.at(3)), opt_float(s.at(2))
            mode = ""
        else:
            cog = opt_float(s.get("true_track"))
            kmh = opt_float(s.get("spd_over_grnd_kmph"))
            kts = opt_float(s.get("spd_over_grnd_kts"))
            mode = (s.get("faa_mode") or "").upper()
        if mode == "N":
            raise NoData("VTG mode N (not valid)")
        speed, unit = (kmh, 1000.0 / 3600.0) if kmh is not None else (kts, KNOT)
        v = self._velocity("VTG", speed, cog, unit)
        if v is None:
            raise NoData("VTG without speed or course")
        return [v] if self.velocity_pref.use("VTG", t) else []

    def _velocity(self, source, speed, course_deg, unit) -> GnssVelocity | None:
        if speed is None:
            return None
        if speed < 0:
            raise ValueError(f"negative speed {speed}")
        speed = speed * unit
        if course_deg is None:
            if speed != 0.0:
                return None  # moving, direction unknown
            course = None
            east = north = 0.0
        else:
            course = math.radians(course_deg)
            east, north = speed * math.sin(course), speed * math.cos(course)
        var = self.cfg.velocity_sigma**2
        return GnssVelocity(east, north, speed, course, var, source)

    def _zda(self, s: Sentence, t: float) -> list:
        tod = time_of_day(s.get("timestamp"))
        day, month, year = opt_int(s.get("day")), opt_int(s.get("month")), opt_int(s.get("year"))
        if tod is None or None in (day, month, year):
            raise NoData("ZDA without time or date")
        if year < 100:  # two-digit year from old devices
            year += 2000 if year < 80 else 1900
        date = _dt.date(year, month, day)
        self.history.check("ZDA", tod, s.text)
        utc = self.clock.set_date(date, tod)
        if not self.time_pref.use("ZDA", t):
            return []
        return [GnssTime(utc, "ZDA")]


def velocity_covariance(v: GnssVelocity) -> list[float]:
    """The 6x6 row-major TwistWithCovariance covariance: horizontal known, rest unknown."""
    cov = [0.0] * 36
    cov[0] = cov[7] = v.variance
    cov[14] = cov[21] = cov[28] = cov[35] = UNKNOWN_VARIANCE
    return cov
