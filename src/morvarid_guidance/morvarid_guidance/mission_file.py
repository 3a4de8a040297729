"""The planner's start-up mission, found, read and planned (pure, no rclpy).

``planner_node`` plans the ``mission_file`` parameter's mission at start with these
functions, and ``morvarid launch`` runs the same ``plan_mission_file`` on the planner's
merged parameters before it starts a node, so that a mission the planner would refuse
fails the launch at once with the planner's own reason.
"""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path
from typing import Any

from morvarid_common.paths import share_dir

from .mission import MissionError, MissionLimits, load_mission
from .planner import DEFAULT_DATUM, Plan, plan_survey


def resolve_mission_file(name: str) -> Path:
    """A path as given if it exists, else ``config/missions/<name>`` of this package."""
    p = Path(name).expanduser()
    if p.exists():
        return p
    cand = share_dir("morvarid_guidance") / "config" / "missions" / name
    if cand.exists():
        return cand
    raise MissionError(f"mission file {name!r} not found (nor in config/missions/)")


def plan_mission_file(
    name: str,
    datum: tuple[float, float, float],
    limits: MissionLimits,
    boat: tuple[float, float] | None = None,
) -> Plan:
    """Find, read and plan a mission file (``MissionError`` with the reason if refused)."""
    return plan_survey(load_mission(resolve_mission_file(name)), datum, limits, boat)


def limits_from_parameters(params: dict[str, Any]) -> MissionLimits:
    """The planner's ``MissionLimits`` from its parameters (same names; defaults else)."""
    names = {f.name for f in fields(MissionLimits)}
    return MissionLimits(**{k: v for k, v in params.items() if k in names})


def datum_from_parameters(params: dict[str, Any]) -> tuple[float, float, float]:
    """The map datum (lat, lon, alt) from the planner's parameters (the default else)."""
    lat, lon, alt = DEFAULT_DATUM
    return (
        float(params.get("datum_lat", lat)),
        float(params.get("datum_lon", lon)),
        float(params.get("datum_alt", alt)),
    )
