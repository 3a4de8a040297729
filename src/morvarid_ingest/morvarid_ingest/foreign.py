"""Other boats' ROS 2 bags (sqlite3 or MCAP) -> a bag on the contract's topic names.

rosbags reads both storages (and rosbag2 metadata versions up to 9). Each topic of a
standard type is mapped to the contract topic of that type (``--remap FROM:=TO`` first,
then by type: NavSatFix -> gnss/fix, Imu -> imu/data, Odometry -> odometry/filtered,
TwistWithCovarianceStamped -> gnss/vel, Range -> sonar/center/depth, String topics whose
messages start with ``$``/``!`` -> gnss/nmea, the raw sentences re-parsed by
``morvarid replay --reparse``); the CDR bytes are copied unchanged. A topic of another
type is listed as unusable; a bag with nothing usable is refused with the list of its
topics and types, so the crew sees what to remap.
"""

from __future__ import annotations

import json
from pathlib import Path

from morvarid_common import contract

BY_TYPE = {
    "sensor_msgs/msg/NavSatFix": contract.GNSS_FIX,
    "sensor_msgs/msg/Imu": contract.IMU_DATA,
    "nav_msgs/msg/Odometry": contract.ODOMETRY,
    "geometry_msgs/msg/TwistWithCovarianceStamped": contract.GNSS_VEL,
    "sensor_msgs/msg/Range": contract.sonar_depth("center"),
    "sensor_msgs/msg/TimeReference": contract.GNSS_TIME_REFERENCE,
}
NMEA_STRING = "std_msgs/msg/String"


class ForeignBagError(RuntimeError):
    """A bag this cannot use (message lists its topics and types)."""


def is_bag(path) -> bool:
    p = Path(path)
    if p.is_dir():
        return (p / "metadata.yaml").exists() or any(p.glob("*.db3")) or any(p.glob("*.mcap"))
    return p.suffix in (".db3", ".mcap")


def _remaps(items) -> dict:
    out = {}
    for r in items:
        if ":=" not in r:
            raise ForeignBagError(f"--remap {r!r}: expected FROM:=TO")
        a, b = r.split(":=", 1)
        out["/" + a.strip("/")] = b.strip("/")
    return out


def plan(connections, remap: dict, first_strings: dict) -> tuple[dict, list]:
    """(topic -> contract topic, [(topic, type, why unusable)])."""
    mapping, unusable = {}, []
    taken = set()
    for topic, msgtype in connections:
        target = remap.get("/" + topic.strip("/"))
        if target is None:
            if msgtype == NMEA_STRING:
                s = first_strings.get(topic, "")
                target = contract.GNSS_NMEA if s[:1] in ("$", "!") else None
                why = "a String topic that does not carry NMEA sentences"
            else:
                target = BY_TYPE.get(msgtype)
                why = f"type {msgtype} has no place in the graph (remap it with --remap)"
            if target is None:
                unusable.append((topic, msgtype, why))
                continue
        if target in taken:
            unusable.append((topic, msgtype, f"a second {target} (remap one of them)"))
            continue
        taken.add(target)
        mapping[topic] = target
    return mapping, unusable


def convert(path, out, remaps=(), datum: str = "auto") -> dict:
    from rosbags.highlevel import AnyReader

    from morvarid_bag import bag as bagmod

    from . import cdr

    src = Path(path)
    bagpath = src if src.is_dir() else src.parent
    remap = _remaps(remaps)
    with AnyReader([bagpath]) as reader:
        conns = [(c.topic, c.msgtype) for c in reader.connections]
        first = {}
        for c in reader.connections:
            if c.msgtype == NMEA_STRING:
                for _, _, raw in reader.messages(connections=[c]):
                    first[c.topic] = cdr.string_from_cdr(raw).lstrip()
                    break
        mapping, unusable = plan(conns, remap, first)
        if not mapping:
            listed = "; ".join(f"{t} ({m}): {w}" for t, m, w in unusable) or "no topics"
            raise ForeignBagError(f"{path}: no topic of a type the graph uses: {listed}")
        custom = {bagmod.SOURCE_KEY: "field", "morvarid.ingest.bag": src.name}
        counts = {}
        with bagmod.BagWriter(out, custom_data=custom) as w:
            for c in reader.connections:
                if c.topic in mapping and not w.has_topic(mapping[c.topic]):
                    w.add_topic(mapping[c.topic], c.msgtype, [bagmod.default_qos(mapping[c.topic])])
            want = [c for c in reader.connections if c.topic in mapping]
            for c, t, raw in reader.messages(connections=want):
                w.write(mapping[c.topic], t, raw)
                counts[mapping[c.topic]] = counts.get(mapping[c.topic], 0) + 1
            summ = {
                "bag": str(src),
                "mapped": {t: mapping[t] for t in sorted(mapping)},
                "messages": counts,
                "unusable": [{"topic": t, "type": m, "why": why} for t, m, why in unusable],
            }
            w.set_custom_data("morvarid.ingest.summary", json.dumps(summ))
            if datum != "auto":
                w.set_custom_data("morvarid.datum", datum)
    return summ


def format_summary(s: dict) -> str:
    lines = [f"{s['bag']}: {sum(s['messages'].values())} messages"]
    for t, target in s["mapped"].items():
        lines.append(f"  {t} -> {target} ({s['messages'].get(target, 0)})")
    for u in s["unusable"]:
        lines.append(f"  not used: {u['topic']} ({u['type']}): {u['why']}")
    return "\n".join(lines)
