"""What the launcher shows of the graph's health, from ``/diagnostics`` (pure, no rclpy).

Design notes: ``docs/design/bringup.md``, section ``morvarid_bringup.health``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

OK, WARN, ERROR, STALE = 0, 1, 2, 3
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR", STALE: "STALE"}


@dataclass(frozen=True)
class Diag:
    """One DiagnosticStatus as plain data."""

    name: str
    level: int
    message: str
    values: dict[str, str] = field(default_factory=dict)

    @property
    def node(self) -> str:
        return self.name.split(":", 1)[0].strip()

    @property
    def part(self) -> str:
        return self.name.split(":", 1)[1].strip() if ":" in self.name else ""


def device_state(d: Diag) -> str:
    """``no port``, ``no data``, ``stale`` or ``ok`` of one driver input's status."""
    if str(d.values.get("connected", "")).lower() == "false":
        return "no port"
    msg = d.message
    if msg.startswith("lost: no valid sentence received") or msg.startswith(
        ("waiting for data", "starting")
    ):
        return "no data"
    if msg.startswith("sentences without data"):
        return "no data"
    if msg.startswith(("lost:", "stale:")):
        return "stale"
    return "ok" if d.level == OK else "stale"


def is_device(d: Diag) -> bool:
    return "connected" in d.values and "port" in d.values


@dataclass
class _Episode:
    level: int
    since: float
    shown: bool  # this episode's line was printed


@dataclass
class _Quiet:
    """Per status name: when a line was last printed and what was held back since."""

    last_shown: float = -1e18
    held: int = 0  # episodes not printed since (a flapping status)


class GraphHealth:
    """Latest diagnostics per name, the lines to print on changes, the status summary.

    ``devices``: the driver node names the profile starts (so "no sensor delivers" is
    said only once every one of them has reported).
    """

    def __init__(
        self, devices: Iterable[str] = (), repeat_after: float = 30.0, silent_after: float = 15.0
    ):
        self.devices = tuple(devices)
        self.repeat_after = repeat_after
        self.silent_after = silent_after
        self._heard: dict[str, float] = {}  # node -> when its diagnostics last came
        self.silent: set[str] = set()  # nodes whose diagnostics stopped coming
        self.latest: dict[str, Diag] = {}
        self._episodes: dict[str, _Episode] = {}
        self._quiet: dict[str, _Quiet] = {}
        self._no_sensor: str | None = None  # the "no sensor delivers" line, while it holds
        self.mission_refused: str | None = None  # the last refusal, until a plan is accepted

    # ------------------------------------------------------------------ input
    def update(self, statuses: Iterable[Diag], now: float) -> list[str]:
        """Take one DiagnosticArray's statuses; return the lines to print now."""
        out = []
        for d in statuses:
            self.latest[d.name] = d
            self._heard[d.node] = now
            if d.node in self.silent:
                self.silent.discard(d.node)
                out.append(f"ok again: {d.node} reports its diagnostics again")
            level = d.level if d.level in LEVEL_NAMES else ERROR
            ep = self._episodes.get(d.name)
            if ep is None:
                ep = _Episode(OK, now, True)
            if level == ep.level:
                continue
            q = self._quiet.setdefault(d.name, _Quiet())
            if level == OK:
                if ep.shown:
                    out.append(
                        f"ok again: {d.name}: {d.message} (was {LEVEL_NAMES[ep.level]} "
                        f"for {now - ep.since:.1f} s)"
                    )
                self._episodes[d.name] = _Episode(OK, now, True)
                continue
            # a status going bad is printed at once; one that keeps going bad and good
            # again (flapping) once per repeat_after, with a count of the episodes held
            # back; a rise to ERROR always
            if now - q.last_shown >= self.repeat_after or level > ep.level >= WARN:
                more = f" (and {q.held} more times in {now - q.last_shown:.0f} s)" if q.held else ""
                out.append(f"{LEVEL_NAMES[level]} {d.name}: {d.message}{more}")
                q.last_shown, q.held = now, 0
                shown = True
            else:
                q.held += ep.level == OK
                shown = ep.shown and ep.level != OK
            self._episodes[d.name] = _Episode(level, now if ep.level == OK else ep.since, shown)
        for name, ep in self._episodes.items():  # held back, still bad: said once it may be
            q = self._quiet.get(name)
            if ep.level != OK and not ep.shown and q and now - q.last_shown >= self.repeat_after:
                d = self.latest[name]
                out.append(
                    f"{LEVEL_NAMES[ep.level]} {name}: {d.message} (for {now - ep.since:.1f} s; "
                    f"went bad {q.held} more times in {now - q.last_shown:.0f} s)"
                )
                q.last_shown, q.held = now, 0
                ep.shown = True
        out += self._check_sensors()
        return out

    def mission_status(self, accepted: bool, reason: str, lines: int | None) -> list[str]:
        """The planner's answer on ``mission/status``: the line to print."""
        if accepted:
            self.mission_refused = None
            n = f" ({lines} lines)" if lines else ""
            return [f"planner: mission accepted{n}: {reason}"]
        self.mission_refused = reason
        return [f"WARN planner: mission refused: {reason} (the current plan, if any, is kept)"]

    def check_silence(self, now: float) -> list[str]:
        """Nodes whose diagnostics stopped coming (hung, or their clock stopped): said once."""
        out = []
        for node, t in self._heard.items():
            if node not in self.silent and now - t > self.silent_after:
                self.silent.add(node)
                out.append(
                    f"WARN {node}: no diagnostics for {now - t:.0f} s "
                    "(the node hangs, or its clock stopped): its last state is stale"
                )
        return out

    def mission_status_text(self, text: str) -> list[str]:
        """A ``mission/status`` message's JSON text (``{"accepted", "reason", "lines"}``)."""
        import json

        try:
            st = json.loads(text)
        except ValueError:
            st = None
        if not isinstance(st, dict):
            return [f"WARN planner: unreadable mission/status message {text[:80]!r}"]
        lines = st.get("lines") if isinstance(st.get("lines"), int) else None
        return self.mission_status(bool(st.get("accepted")), str(st.get("reason", "")), lines)

    def _check_sensors(self) -> list[str]:
        inputs = [d for d in self.latest.values() if is_device(d)]
        if not self.devices or not inputs:
            return []
        if not set(self.devices) <= {d.node for d in inputs}:
            return []  # not every driver has reported yet
        states = [(d, device_state(d)) for d in inputs]
        if any(s == "ok" for _, s in states):
            if self._no_sensor is not None:
                self._no_sensor = None
                return ["ok again: a sensor delivers data"]
            return []
        if all(s == "no port" for _, s in states):
            ports = ", ".join(f"{d.name} {d.values.get('port', '?')}" for d, _ in states)
            line = f"ERROR every device port is missing ({ports}): no sensor delivers data"
        else:
            what = ", ".join(f"{d.name} {s}" for d, s in states)
            line = f"ERROR no sensor delivers data ({what})"
        key = line.split(" (", 1)[0]
        if self._no_sensor == key:
            return []
        self._no_sensor = key
        return [line]

    # ------------------------------------------------------------------ output
    def summary(self) -> str:
        """The health part of the status line ('' before any diagnostics)."""
        parts = []
        by_node: dict[str, list[tuple[str, str]]] = {}
        for d in sorted(self.latest.values(), key=lambda d: d.name):
            if is_device(d):
                state = "silent" if d.node in self.silent else device_state(d)
                by_node.setdefault(d.node, []).append((d.part or d.node, state))
        devs = []
        for node, inputs in by_node.items():
            if len(inputs) == 1:
                devs.append(f"{node} {inputs[0][1]}")
            else:
                states = {s for _, s in inputs}
                if len(states) == 1:
                    devs.append(f"{node} {states.pop()}")
                else:
                    devs.append(f"{node} " + "/".join(f"{p} {s}" for p, s in inputs))
        if devs:
            parts.append(", ".join(devs))
        fix = next(
            (d.values["fix_quality"] for d in self.latest.values() if "fix_quality" in d.values),
            None,
        )
        if fix is not None:
            gnss = next(d for d in self.latest.values() if "fix_quality" in d.values)
            if gnss.node in self.silent:
                fix = "unknown"
            elif is_device(gnss) and device_state(gnss) != "ok":
                fix = "none"
            parts.append(f"fix {fix.lstrip('0123456789 ') or fix}")
        ekf = next((d for d in self.latest.values() if d.part == "filter"), None)
        if ekf is not None:
            state = "silent" if ekf.node in self.silent else _short(ekf.message, 40)
            parts.append(f"ekf {state}")
        arb = next(
            (d for d in self.latest.values() if "mode" in d.values and "failsafes" in d.values),
            None,
        )
        if arb is not None:
            silent = " (silent)" if arb.node in self.silent else ""
            parts.append(f"mode {arb.values['mode']}{silent}")
            fs = str(arb.values["failsafes"])
            parts.append("failsafes none" if fs in ("", "none") else f"FAILSAFES {fs}")
        if self.mission_refused:
            parts.append(f"mission REFUSED: {_short(self.mission_refused, 60)}")
        return " | ".join(parts)


def _short(text: str, n: int) -> str:
    return text if len(text) <= n else text[: n - 3] + "..."


def from_message(msg) -> list[Diag]:
    """A diagnostic_msgs/DiagnosticArray's statuses as ``Diag`` (duck-typed, no import)."""
    out = []
    for s in msg.status:
        level = s.level
        if isinstance(level, bytes | bytearray):
            level = level[0] if level else 0
        out.append(
            Diag(
                name=str(s.name),
                level=int(level),
                message=str(s.message),
                values={str(kv.key): str(kv.value) for kv in s.values},
            )
        )
    return out
