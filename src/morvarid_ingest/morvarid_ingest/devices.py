"""Which device a sentence came from, and proprietary fields mapped to quantities.

Default assignment by sentence type, whatever the talker (a multiplexer or an NMEA
2000 gateway puts any talker in front: ``IN``, ``II``, ``02``...): GNSS types -> gnss,
heading types -> compass, PASHR/VNYMR -> imu, depth and water temperature ->
sonar_center, ``!`` sentences (AIS) -> ais, anything else (wind, XDR, text,
unknown proprietary) -> other (kept raw on ``field/nmea``).

Design notes: ``docs/design/ingest.md``, section ``morvarid_ingest.devices``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import yaml

SONARS = ("sonar_port", "sonar_center", "sonar_stbd")
DEVICES = ("gnss", "compass", "imu", *SONARS, "ais", "other", "ignore")
QUANTITIES = ("heading", "roll", "pitch", "depth")
GNSS_TYPES = frozenset(
    "GGA GLL GSA GSV GST RMC VTG ZDA GNS GBS GRS DTM RMB RMA GBQ GPQ TXT_GNSS".split()
)
TYPES = {
    **{t: "gnss" for t in GNSS_TYPES},
    **{t: "compass" for t in ("HDT", "HDG", "HDM", "ROT", "THS")},
    **{t: "sonar_center" for t in ("DBT", "DPT", "DBS", "DBK", "MTW")},
}
PROPRIETARY = {"PASHR": "imu", "VNYMR": "imu"}


class DeviceMapError(ValueError):
    """A device map file that cannot be used (message says why)."""


@dataclass
class FieldRule:
    sentence: str
    device: str
    quantities: dict  # quantity -> field index
    match: dict = field(default_factory=dict)  # field index -> text
    scale: float = 1.0

    def applies(self, fields: list[str]) -> bool:
        return all(i < len(fields) and fields[i].strip() == v for i, v in self.match.items())


class DeviceMap:
    """address -> device (cached), and the field rules per sentence."""

    def __init__(self, assign: dict | None = None, fields: list | None = None):
        self.assign = {str(k).upper(): str(v) for k, v in (assign or {}).items()}
        for k, v in self.assign.items():
            if v not in DEVICES:
                raise DeviceMapError(f"assign {k}: {v!r} is not one of {', '.join(DEVICES)}")
        self.rules: dict[str, list[FieldRule]] = {}
        for i, r in enumerate(fields or []):
            rule = self._rule(i, r)
            self.rules.setdefault(rule.sentence, []).append(rule)
        self._cache: dict[str, str] = {}

    @staticmethod
    def _rule(i: int, r) -> FieldRule:
        if not isinstance(r, dict) or "sentence" not in r or "device" not in r:
            raise DeviceMapError(f"fields[{i}]: needs sentence and device")
        q = {k: int(r[k]) for k in QUANTITIES if k in r}
        if not q:
            raise DeviceMapError(f"fields[{i}]: name at least one of {', '.join(QUANTITIES)}")
        if r["device"] not in DEVICES:
            raise DeviceMapError(f"fields[{i}]: device {r['device']!r} unknown")
        if "depth" in q and r["device"] not in SONARS:
            raise DeviceMapError(f"fields[{i}]: a depth belongs to one of {', '.join(SONARS)}")
        match = {int(k): str(v) for k, v in (r.get("match") or {}).items()}
        return FieldRule(
            str(r["sentence"]).upper(), r["device"], q, match, float(r.get("scale", 1))
        )

    @classmethod
    def load(cls, path) -> DeviceMap:
        if path is None:
            return cls()
        try:
            doc = yaml.safe_load(Path(path).read_text()) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise DeviceMapError(f"{path}: {exc}") from exc
        if not isinstance(doc, dict) or set(doc) - {"assign", "fields"}:
            raise DeviceMapError(f"{path}: top-level keys are assign and fields")
        return cls(doc.get("assign"), doc.get("fields"))

    def device(self, address: str, start: str = "$") -> str:
        key = start + address
        dev = self._cache.get(key)
        if dev is None:
            dev = self._lookup(address, start)
            self._cache[key] = dev
        return dev

    def _lookup(self, address: str, start: str) -> str:
        a = self.assign
        proprietary = address[:1] == "P" and not address[1:2].isdigit()
        formatter = "" if proprietary else address[2:]
        talker = "" if proprietary else address[:2]
        for key in (address, f"talker:{talker}" if talker else "", formatter, address[:4]):
            if key and key in a:
                return a[key]
        if address in self.rules:
            return self.rules[address][0].device
        if start == "!":
            return "ais"
        if proprietary or address in PROPRIETARY:
            return PROPRIETARY.get(address, "other")
        if formatter in self.rules:
            return self.rules[formatter][0].device
        return TYPES.get(formatter, "other")

    def field_rules(self, address: str) -> list[FieldRule]:
        return self.rules.get(address) or self.rules.get(address[2:]) or []
