"""A device map's field rules -> the drivers' outputs -> ROS messages.

A rule names field indexes of a sentence no driver reads (a proprietary attitude
sentence, XDR pitch and roll, a depth in an odd unit): heading (deg true, clockwise from
North) -> compass/heading, roll/pitch (deg, positive starboard down / bow up as NMEA
XDR) -> imu/data (yaw unmeasured), depth (m below the transducer, times ``scale``) ->
sonar/<name>/depth. They are built as the drivers build theirs (``compass.Heading``,
``imu.ImuSample``, ``sonar.Depth``) and converted by ``ros_convert`` with the drivers'
default sigmas, so they look like the live drivers' messages.
"""

from __future__ import annotations

import math

from morvarid_common import contract


def _value(fields, i, scale):
    if i >= len(fields) or not fields[i].strip():
        return None
    v = float(fields[i]) * scale
    return v if math.isfinite(v) else None


def messages(rule, fields, t: float, reparser) -> list:
    from morvarid_drivers.core import UNKNOWN_VARIANCE

    from morvarid_drivers import compass, imu, ros_convert, sonar

    try:
        vals = {q: _value(fields, i, rule.scale) for q, i in rule.quantities.items()}
    except ValueError:
        return []
    out = []
    cfg = reparser.cfg if reparser is not None else {}
    hdg = vals.get("heading")
    if hdg is not None:
        c = cfg.get("compass") or compass.CompassConfig()
        h = compass.Heading(compass.heading_to_yaw(hdg), math.radians(c.heading_sigma_deg) ** 2,
                            None, None, hdg % 360.0, rule.sentence)  # fmt: skip
        out.append((contract.COMPASS_HEADING, ros_convert.heading_imu(h, t, c.frame_id)))
    roll, pitch = vals.get("roll"), vals.get("pitch")
    if roll is not None or pitch is not None:
        c = cfg.get("imu") or imu.ImuConfig()
        r, p = math.radians(roll or 0.0), -math.radians(pitch or 0.0)  # bow up -> FLU -pitch
        rp = math.radians(c.roll_pitch_sigma_deg) ** 2
        cov = (rp if roll is not None else UNKNOWN_VARIANCE, 0.0, 0.0,
               0.0, rp if pitch is not None else UNKNOWN_VARIANCE, 0.0,
               0.0, 0.0, UNKNOWN_VARIANCE)  # fmt: skip
        s = imu.ImuSample(imu.quaternion_from_euler(r, p, 0.0), cov, None, None, None, None,
                          None, (r, p, 0.0), rule.sentence)  # fmt: skip
        out.append((contract.IMU_DATA, ros_convert.imu(s, t, c.frame_id)))
    depth = vals.get("depth")
    if depth is not None and depth >= 0:
        c = cfg.get("sonar") or sonar.SonarConfig()
        name = rule.device.split("_", 1)[1]
        i = c.names.index(name) if name in c.names else 0
        d = sonar.Depth(name, depth + c.offset(i), depth, c.offset(i), rule.sentence)
        msg = ros_convert.range_msg(d, t, c.frame_id(i), c.field_of_view, c.min_range, c.max_range)
        out.append((contract.sonar_depth(name), msg))
    return out
