"""Survey lines found in a recorded track (a bag without a mission plan).

Design notes: ``docs/design/report.md``, section ``morvarid_report.tracklines``.
"""

from __future__ import annotations

import math

import numpy as np
from morvarid_common.angles import wrap_pi
from morvarid_common.timeutil import stamp_or_log_time


def find_lines(t, x, y, min_length: float = 50.0, max_turn_deg: float = 10.0, window=5.0):
    """Straight runs of a track as ``stats.SurveyLine`` (see module doc)."""
    from .stats import SurveyLine

    xy = np.column_stack([np.asarray(x, float), np.asarray(y, float)])
    if len(xy) < 3:
        return []
    step = np.hypot(*np.diff(xy, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(step)])
    j = np.searchsorted(s, s + window)  # first point at least `window` m ahead
    ok = j < len(xy)
    course = np.full(len(xy), np.nan)
    jj = j[ok]
    course[ok] = np.arctan2(xy[jj, 1] - xy[ok, 1], xy[jj, 0] - xy[ok, 0])
    tol = math.radians(max_turn_deg)
    lines = []
    i = 0
    n = len(xy)
    while i < n:
        if np.isnan(course[i]):
            i += 1
            continue
        k = i
        while k + 1 < n and not np.isnan(course[k + 1]):
            if abs(wrap_pi(course[k + 1] - course[i])) > tol:
                break
            k += 1
        end = min(j[k], n - 1)
        if math.hypot(*(xy[end] - xy[i])) >= min_length:
            lines.append(_fit(len(lines), xy[i : end + 1], SurveyLine))
        i = k + 1
    return lines


def _fit(index, pts, cls):
    c = pts.mean(axis=0)
    _, _, vt = np.linalg.svd(pts - c, full_matrices=False)
    d = vt[0]
    if np.dot(pts[-1] - pts[0], d) < 0:
        d = -d
    a = c + d * np.dot(pts[0] - c, d)
    b = c + d * np.dot(pts[-1] - c, d)
    return cls(index, (float(a[0]), float(a[1])), (float(b[0]), float(b[1])))


def bag_datum(custom: dict):
    from morvarid_bag import bag as bagmod

    return bagmod.parse_datum(custom)


def _fixes(reader):
    """(t, lat, lon, var_e, var_n) rows of a bag's gnss/fix with STATUS_FIX or better, in
    time order (variances 1 m^2 when the fix has none), or None with fewer than two."""
    from morvarid_common import contract

    topic = reader.find(contract.GNSS_FIX)
    if topic is None:
        return None
    rows = []
    for _, log_ns, raw in reader.messages([topic]):
        m = reader.decode(topic, raw)
        if m.status.status < 0 or not (math.isfinite(m.latitude) and math.isfinite(m.longitude)):
            continue
        c = m.position_covariance
        known = m.position_covariance_type > 0
        rows.append((stamp_or_log_time(m.header, log_ns), m.latitude, m.longitude,
                     c[0] if known else 1.0, c[4] if known else 1.0))  # fmt: skip
    if len(rows) < 2:
        return None
    a = np.asarray(rows, float)
    return a[np.argsort(a[:, 0], kind="stable")]


def _enu_course_speed(a, datum):
    from morvarid_common.geodesy import geodetic_to_enu

    e, n, _ = geodetic_to_enu(a[:, 1], a[:, 2], np.zeros(len(a)), datum)
    e, n = np.asarray(e, float), np.asarray(n, float)
    de, dn, dt = np.gradient(e), np.gradient(n), np.gradient(a[:, 0])
    speed = np.nan_to_num(np.hypot(de, dn) / np.where(dt > 0, dt, np.nan))
    return e, n, np.arctan2(dn, de), speed


def fix_track(reader):
    """(t, x, y, course, speed, datum) from a bag's gnss/fix, or None without fixes."""
    a = _fixes(reader)
    if a is None:
        return None
    datum = bag_datum(reader.custom_data) or (a[0, 1], a[0, 2], 0.0)
    e, n, course, speed = _enu_course_speed(a, datum)
    return a[:, 0], e, n, course, speed, datum


def datum_of_bags(paths):
    """The ``morvarid.datum`` of the first bag that has one (field bags), else None."""
    from morvarid_bag import bag as bagmod

    for p in paths:
        try:
            d = bag_datum(bagmod.read_metadata(bagmod.bag_dir(p)).get("custom_data") or {})
        except (bagmod.BagError, ValueError):
            continue
        if d is not None:
            return d
    return None


def fix_pose_rows(reader, datum) -> list:
    """Pose rows in the layout ``bathy.load_survey`` builds from odometry (t, x, y,
    quaternion, var_x, var_y, cov_xy, var_yaw, speed) from gnss/fix: the fix's own
    horizontal variances (NavSatFix ENU covariance; 1 m^2 when unknown), the course over
    ground as heading with a (10 deg)^2 variance."""
    from morvarid_common.angles import quaternion_from_yaw

    a = _fixes(reader)
    if a is None:
        return []
    e, n, course, speed = _enu_course_speed(a, datum)
    var_yaw = math.radians(10.0) ** 2
    return [
        (
            a[i, 0],
            e[i],
            n[i],
            *quaternion_from_yaw(float(course[i])),
            a[i, 3],
            a[i, 4],
            0.0,
            var_yaw,
            float(speed[i]),
        )  # fmt: skip
        for i in range(len(a))
    ]
