"""``planner_node`` (node name ``planner``): missions in, survey plan out.

Design notes: ``docs/design/guidance.md``, section ``morvarid_guidance.planner_node``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from geometry_msgs.msg import PoseStamped
from morvarid_common import contract
from morvarid_common.config import declare_config, param
from morvarid_common.diagnostics import OK, WARN, DiagnosticsTimer, Status
from morvarid_common.qos import LATCHED
from morvarid_common.runner import run_node
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from rclpy.node import Node
from std_msgs.msg import String

from .mission import MissionError, MissionLimits, load_mission, mission_from_dict, parse_mission
from .mission_file import resolve_mission_file
from .planner import Plan, plan_survey, plan_to_geojson


@dataclass(frozen=True)
class PlannerConfig:
    mission_file: str = param("", "mission YAML at start: a path or a name in config/missions/")
    datum_lat: float = param(
        contract.DEFAULT_DATUM[0], "deg, map origin latitude (shared with the EKF)"
    )
    datum_lon: float = param(contract.DEFAULT_DATUM[1], "deg, map origin longitude")
    datum_alt: float = param(contract.DEFAULT_DATUM[2], "m, map origin ellipsoidal altitude")
    frame_id: str = param(contract.MAP_FRAME, "frame of mission/path")
    max_lines: int = param(200, "refuse missions with more survey lines")
    max_points: int = param(200000, "refuse missions with more path points")
    max_extent: float = param(20000.0, "m, refuse corners farther from the datum")
    min_edge: float = param(0.5, "m, shorter edges make a degenerate quadrilateral")
    turning_diameter: float = param(10.0, "m, boat turning diameter: closer lines get bulb turns")
    use_boat_position: bool = param(True, "start at the path end nearest the boat (odometry)")
    boat_wait_s: float = param(
        30.0, "s a mission waits for the first boat position (then planned, re-ordered once)"
    )
    geojson_file: str = param("", "write each accepted plan as GeoJSON here ('' = off)")

    def limits(self) -> MissionLimits:
        return MissionLimits(
            max_lines=self.max_lines,
            max_points=self.max_points,
            max_extent=self.max_extent,
            min_edge=self.min_edge,
            turning_diameter=self.turning_diameter,
        )

    def validate(self) -> None:
        if not -90.0 <= self.datum_lat <= 90.0 or not -180.0 <= self.datum_lon <= 180.0:
            raise ValueError("datum_lat/datum_lon out of range")
        self.limits().validate()
        if not (math.isfinite(self.boat_wait_s) and self.boat_wait_s >= 0):
            raise ValueError(f"boat_wait_s must be >= 0, got {self.boat_wait_s}")


def path_message(plan: Plan, frame_id: str, stamp) -> PathMsg:
    msg = PathMsg()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    pts = plan.points
    n = len(pts)
    for i in range(n):
        j0, j1 = (i, i + 1) if i + 1 < n else (i - 1, i)
        yaw = math.atan2(pts[j1][1] - pts[j0][1], pts[j1][0] - pts[j0][0])
        ps = PoseStamped()
        ps.header = msg.header
        ps.pose.position.x = float(pts[i][0])
        ps.pose.position.y = float(pts[i][1])
        ps.pose.orientation.z = math.sin(0.5 * yaw)
        ps.pose.orientation.w = math.cos(0.5 * yaw)
        msg.poses.append(ps)
    return msg


class PlannerNode(Node):
    def __init__(self, **kwargs):
        super().__init__("planner", **kwargs)
        self.cfg = declare_config(self, PlannerConfig)
        self.datum = (self.cfg.datum_lat, self.cfg.datum_lon, self.cfg.datum_alt)
        self.limits = self.cfg.limits()
        self.plan: Plan | None = None
        self.boat: tuple[float, float] | None = None
        self.accepted = 0
        self.refused = 0
        self.last_reason = ""
        # a mission waiting for the boat position: (mission, source, node time it came)
        self._waiting: tuple | None = None
        self._reorder: tuple | None = None  # (mission, source) planned without a position
        self.reordered = 0
        self.pub_path = self.create_publisher(PathMsg, contract.MISSION_PATH, LATCHED)
        self.pub_plan = self.create_publisher(String, contract.MISSION_PLAN, LATCHED)
        self.pub_status = self.create_publisher(String, contract.MISSION_STATUS, LATCHED)
        self.pub_preview = self.create_publisher(String, contract.MISSION_PREVIEW, 10)
        self.create_subscription(String, contract.MISSION_REQUEST, self._on_request, 10)
        if self.cfg.use_boat_position:
            self.create_subscription(Odometry, contract.ODOMETRY, self._on_odom, 10)
        self.diagnostics = DiagnosticsTimer(self, self._status)
        if self.cfg.use_boat_position:
            self.create_timer(0.5, self._check_wait)
        if self.cfg.mission_file:
            # the launcher plans the same file with plan_mission_file before it starts the
            # graph; here it may wait for the boat's position to choose its start
            try:
                mission = load_mission(resolve_mission_file(self.cfg.mission_file))
            except MissionError as exc:
                self._answer(False, f"mission_file: {exc}", 0)
            else:
                self._try(mission, source=f"mission_file {self.cfg.mission_file}")

    # ------------------------------------------------------------------ inputs
    def _on_odom(self, msg: Odometry) -> None:
        p = msg.pose.pose.position
        if math.isfinite(p.x) and math.isfinite(p.y):
            first = self.boat is None
            self.boat = (float(p.x), float(p.y))
            if first and self._waiting is not None:
                mission, source, _ = self._waiting
                self._waiting = None
                self._try(mission, source)
            elif first and self._reorder is not None:
                mission, source = self._reorder
                self._reorder = None
                self.reordered += 1
                self._try(mission, f"{source} (re-ordered from the boat's first position)")

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _check_wait(self) -> None:
        if self._waiting is None:
            return
        mission, source, since = self._waiting
        now = self._now()
        if since <= 0.0 < now:  # came before the clock (sim time 0): count from the clock
            self._waiting = (mission, source, now)
            return
        if now - since >= self.cfg.boat_wait_s:
            self._waiting = None
            self.get_logger().warning(
                f"no boat position within {self.cfg.boat_wait_s:g} s: planning "
                f"{mission.name!r} without it (re-ordered once the position comes)"
            )
            self._reorder = (mission, source)
            self._try(mission, source, wait=False)

    def _on_request(self, msg: String) -> None:
        try:
            raw = json.loads(msg.data)
        except ValueError:
            raw = None
        if isinstance(raw, dict) and raw.get("preview") is not None:
            self._preview(raw.pop("preview"), raw)
            return
        try:
            mission = parse_mission(msg.data)
        except MissionError as exc:
            self._answer(False, str(exc), 0)
            return
        self._try(mission, source=contract.MISSION_REQUEST)

    def _preview(self, pid, raw: dict) -> None:
        """Plan ``raw`` as a request would be, publish it on mission/preview, run nothing."""
        out = {"preview": pid, "accepted": False, "reason": "", "lines": 0, "plan": None}
        try:
            plan = plan_survey(mission_from_dict(raw), self.datum, self.limits, self.boat)
        except MissionError as exc:
            out["reason"] = str(exc)
        else:
            out.update(accepted=True, lines=len(plan.lines), plan=plan.to_dict())
            out["reason"] = f"{len(plan.lines)} lines, {plan.length:.0f} m (preview, not run)"
        self.pub_preview.publish(String(data=json.dumps(out)))

    # ------------------------------------------------------------------ planning
    def _try(self, mission, source: str, wait: bool = True) -> None:
        try:
            plan = plan_survey(mission, self.datum, self.limits, self.boat)
        except MissionError as exc:
            self._answer(False, str(exc), 0)
            return
        if self.cfg.use_boat_position and self.boat is None:
            if wait and self.cfg.boat_wait_s > 0:
                self._waiting = (mission, source, self._now())
                self._reorder = None
                self._answer(
                    True,
                    f"{source}: {plan.name or 'mission'} accepted; planned once the boat's "
                    "position is known",
                    len(plan.lines),
                )
                self.get_logger().info(
                    f"mission {plan.name!r} waits for the boat's position to choose its start"
                )
                return
            self._reorder = (mission, source)
        else:
            self._reorder = None
        self._waiting = None
        self._accept(plan, source)

    def _accept(self, plan: Plan, source: str) -> None:
        self.plan = plan
        self._publish_plan(plan)
        self._answer(True, f"{source}: {plan.name or 'mission'} planned", len(plan.lines))
        self.get_logger().info(
            f"plan {plan.name!r}: {len(plan.lines)} lines, {len(plan.points)} points, "
            f"{plan.length:.0f} m, turn radius {plan.turn_radius:.1f} m; "
            + plan.extra.get("start", {}).get("text", "")
        )
        if self.cfg.geojson_file:
            try:
                Path(self.cfg.geojson_file).write_text(json.dumps(plan_to_geojson(plan)))
            except OSError as exc:
                self.get_logger().error(f"cannot write {self.cfg.geojson_file}: {exc}")

    def _answer(self, accepted: bool, reason: str, lines: int) -> None:
        if accepted:
            self.accepted += 1
        else:
            self.refused += 1
            self.get_logger().warning(f"mission refused: {reason} (current plan kept)")
        self.last_reason = reason
        self.pub_status.publish(
            String(data=json.dumps({"accepted": accepted, "reason": reason, "lines": lines}))
        )

    def _publish_plan(self, plan: Plan) -> None:
        stamp = self.get_clock().now().to_msg()
        self.pub_path.publish(path_message(plan, self.cfg.frame_id, stamp))
        self.pub_plan.publish(String(data=plan.to_json()))

    def _status(self) -> Status:
        values = {
            "accepted": self.accepted,
            "refused": self.refused,
            "last_reason": self.last_reason,
            "lines": len(self.plan.lines) if self.plan else 0,
            "points": len(self.plan.points) if self.plan else 0,
            "start": self.plan.extra.get("start", {}).get("text", "") if self.plan else "",
            "reordered": self.reordered,
        }
        if self._waiting is not None:
            return Status(WARN, "mission waiting for the boat's position", values)
        if self.plan is None:
            return Status(WARN, "no plan", values)
        return Status(OK, f"plan {self.plan.name!r}: {len(self.plan.lines)} lines", values)


def main(args=None) -> int:
    return run_node(lambda: PlannerNode(), args)


if __name__ == "__main__":
    raise SystemExit(main())
