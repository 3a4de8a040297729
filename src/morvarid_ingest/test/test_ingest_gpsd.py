"""The GNSS driver against gpsd's own decoding of a real receiver's log.

gpsd's regression log ``humminbird-M37.log`` (a powerboat, 2006; BSD-2-Clause, see
data/field/gpsd/SOURCE.md) and the TPV records of its ``.chk``: the driver, fed the log
as a serial stream, must give at least 95 % of gpsd's fixes (same time of day and
position), and every fix it gives must be carried by a checksum-valid GGA, RMC or GLL
of the log (no invented fix). The receiver sends RMC, GLL and GGA in turn (one per
second) and its clock jumps back 13 s: the driver's epoch rule and shared time-base
reset are what this measures.
"""

import json
from pathlib import Path

import pynmea2
from morvarid_drivers.core import DriverCore

from morvarid_drivers import gnss

DATA = Path(__file__).parent / "data" / "field" / "gpsd"


def driver_fixes(log: Path) -> list[tuple[float, float, float]]:
    cfg = gnss.GnssConfig()
    core = DriverCore(gnss.GnssMapper(cfg), gnss.SUPPORTED, cfg)
    out = []
    for i, line in enumerate(log.read_bytes().splitlines(keepends=True)):
        _, outs = core.feed(line, 0.5 * i)
        for o in outs:
            if isinstance(o, gnss.GnssFix) and o.status >= gnss.STATUS_FIX:
                out.append((o.utc % 86400.0, o.latitude, o.longitude))
    return out


def gpsd_fixes(chk: Path) -> set[tuple[float, float, float]]:
    fixes = set()
    for line in chk.read_text().splitlines():
        r = json.loads(line)
        if r.get("class") == "TPV" and r.get("mode", 0) >= 2 and "lat" in r:
            hh, mm, ss = r["time"][11:23].split(":")
            tod = int(hh) * 3600 + int(mm) * 60 + float(ss)
            fixes.add((round(tod, 3), round(r["lat"], 6), round(r["lon"], 6)))
    return fixes


def sentence_positions(log: Path) -> set[tuple[float, float, float]]:
    """(time of day, lat, lon) of every checksum-valid GGA/RMC/GLL, parsed by pynmea2."""
    out = set()
    for line in log.read_text().splitlines():
        if not line.startswith("$"):
            continue
        try:
            m = pynmea2.parse(line, check=True)
        except pynmea2.ParseError:
            continue
        if m.sentence_type in ("GGA", "RMC", "GLL") and m.lat and m.timestamp:
            ts = m.timestamp
            tod = ts.hour * 3600 + ts.minute * 60 + ts.second + ts.microsecond * 1e-6
            out.add((round(tod, 3), round(m.latitude, 6), round(m.longitude, 6)))
    return out


def test_driver_gives_gpsds_fixes_and_no_other():
    log = DATA / "humminbird-M37.log"
    ours = driver_fixes(log)
    key = {(round(t, 3), round(a, 6), round(b, 6)) for t, a, b in ours}
    theirs = gpsd_fixes(DATA / "humminbird-M37.log.chk.tpv")
    assert len(theirs) == 31
    found = theirs & key
    share = len(found) / len(theirs)
    print(f"humminbird-M37: {len(found)} of gpsd's {len(theirs)} fixes ({100 * share:.1f} %), "
          f"{len(ours)} driver fixes")  # fmt: skip
    assert share >= 0.95
    carried = sentence_positions(log)
    assert key <= carried  # every fix is a valid sentence's position at its time
    assert len(key) == len(ours)  # never two fixes for one (time, position)
