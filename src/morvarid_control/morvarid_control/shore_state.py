"""The shore link's bookkeeping (pure): latest telemetry with its age, pending requests.

``Telemetry`` keeps the newest value of each telemetry topic with its receive time and
gives the fields of a ``telemetry`` message (``protocol.telemetry_message``), a value
older than ``stale_after`` sent as null. ``Requests`` tracks the commands waiting for
the mode arbiter (``control/response``, by request id), the one mission waiting for
the planner (``mission/status``) and the plan previews waiting for it
(``mission/preview``, by preview id), and which of them have timed out.
``shore_link_node`` is the rclpy adapter; the protocol is in ``protocol.py``.
"""

from __future__ import annotations

from morvarid_common import contract

from . import protocol as P


class Telemetry:
    def __init__(self, stale_after: float):
        self.stale_after = float(stale_after)
        self.fix = None  # (t, lat, lon, status)
        self.odom = None  # (t, e, n, yaw, speed)
        self.depth: dict[str, tuple[float, float]] = {}
        self.temp = None  # (t, celsius)
        self.battery = None  # (t, voltage, fraction)
        self.cte = None  # (t, m)
        self.progress: dict = {}  # {"t": t, **guidance/progress}
        self.plan: dict | None = None
        self.plan_id = 0
        self.mode = None
        self.failsafes: list = []
        self.obstacles = None  # (t, [Track]) from ``obstacles`` (obstacle_node)

    def fresh(self, item, now: float) -> bool:
        return item is not None and now - item[0] <= self.stale_after

    def fields(self, now: float) -> dict:
        """The keyword fields of ``protocol.telemetry_message`` at ``now``."""
        kw = {}
        if self.fresh(self.fix, now):
            _, kw["lat"], kw["lon"], kw["fix"] = self.fix
        if self.fresh(self.odom, now):
            _, kw["east"], kw["north"], yaw, kw["speed"] = self.odom
            kw["yaw"] = yaw
            kw["heading_deg"] = P.yaw_to_heading_deg(yaw)
        for side in ("port", "center", "stbd"):
            d = self.depth.get(side)
            if self.fresh(d, now):
                kw[f"depth_{side}"] = d[1]
        if self.fresh(self.temp, now):
            kw["water_temp"] = self.temp[1]
        if self.fresh(self.battery, now):
            kw["battery_voltage"], kw["battery_fraction"] = self.battery[1:]
        if self.fresh(self.cte, now):
            kw["cte"] = self.cte[1]
        pr = self.progress
        if pr and now - pr["t"] <= self.stale_after:
            for k in ("line", "lines", "state", "fraction"):
                kw[k] = pr.get(k)
            kw["time_left"] = pr.get("time_left_s")
        if self.fresh(self.obstacles, now):
            lat, lon, alt = contract.DEFAULT_DATUM
            datum = (self.plan or {}).get("datum") or {"lat": lat, "lon": lon, "alt": alt}
            boat = (kw["east"], kw["north"]) if "east" in kw else None
            kw["obstacles"] = P.obstacle_items(self.obstacles[1], datum, boat)
        if self.plan is not None:
            kw["path_id"] = self.plan_id
            kw["target"] = P.line_target(self.plan, kw.get("line"))
        return kw


class Requests:
    """Commands sent to the arbiter and the planner, until answered or timed out."""

    def __init__(self, request_timeout: float, mission_timeout: float):
        self.request_timeout = float(request_timeout)
        self.mission_timeout = float(mission_timeout)
        self.pending: dict[str, tuple] = {}  # request id -> (client, cmd id, cmd, deadline)
        self.mission = None  # (client, cmd id, deadline)
        self.previews: dict[str, tuple] = {}  # preview id -> (client, cmd id, deadline)
        self._n = 0

    def to_arbiter(self, client: int, cid, name: str, now: float) -> str:
        """Register a command for the mode arbiter; its request id."""
        self._n += 1
        rid = f"shore-{self._n}"
        self.pending[rid] = (client, cid, name, now + self.request_timeout)
        return rid

    def arbiter_answer(self, rid) -> tuple | None:
        """(client, cmd id, cmd) of the request ``rid`` answers, or None (not ours)."""
        entry = self.pending.pop(rid, None) if isinstance(rid, str) else None
        return None if entry is None else entry[:3]

    def to_preview(self, client: int, cid, now: float) -> str:
        """Register a plan preview for the planner; its preview id."""
        self._n += 1
        pid = f"shore-preview-{self._n}"
        self.previews[pid] = (client, cid, now + self.mission_timeout)
        return pid

    def preview_answer(self, pid) -> tuple | None:
        """(client, cmd id) of the preview ``pid`` answers, or None (not ours)."""
        entry = self.previews.pop(pid, None) if isinstance(pid, str) else None
        return None if entry is None else entry[:2]

    def to_planner(self, client: int, cid, now: float) -> bool:
        """Register a mission request; False when one is already pending."""
        if self.mission is not None:
            return False
        self.mission = (client, cid, now + self.mission_timeout)
        return True

    def planner_answer(self) -> tuple | None:
        """(client, cmd id) of the pending mission request, now answered, or None."""
        if self.mission is None:
            return None
        client, cid, _ = self.mission
        self.mission = None
        return client, cid

    def expired(self, now: float) -> list[tuple]:
        """The requests past their deadline, removed: ``(client, cmd id, cmd, reason)``."""
        out = []
        for rid, (client, cid, name, deadline) in list(self.pending.items()):
            if now > deadline:
                del self.pending[rid]
                why = f"no answer from the mode arbiter within {self.request_timeout:g} s"
                out.append((client, cid, name, why))
        why = f"no answer from the planner within {self.mission_timeout:g} s"
        for pid, (client, cid, deadline) in list(self.previews.items()):
            if now > deadline:
                del self.previews[pid]
                out.append((client, cid, "preview", why))
        if self.mission is not None and now > self.mission[2]:
            client, cid, _ = self.mission
            self.mission = None
            why = f"no answer from the planner within {self.mission_timeout:g} s"
            out.append((client, cid, "mission", why))
        return out
