"""Checks ``morvarid launch`` makes before it starts a node (pure, no rclpy).

A mission the planner would refuse must fail the launch at once, with the planner's
reason, rather than leave the user looking at "12/12 nodes up" while the planner's log
says why nothing moves. ``check_missions`` runs the planner's own start-up code
(``morvarid_guidance.mission_file.plan_mission_file``) on each planner node's merged
parameters, exactly as the node will see them.
"""

from __future__ import annotations

from pathlib import Path

from .profiles import Profile, ProfileError, node_parameters

PLANNER = ("morvarid_guidance", "planner_node")


class MissionRefused(ProfileError):
    """A planner's start-up mission is refused; ``str()`` names the node and the reason."""


def check_missions(profile: Profile, run_dir: Path) -> list[str]:
    """Plan every planner's ``mission_file``; one line per plan, MissionRefused if not."""
    from morvarid_guidance.mission import MissionError
    from morvarid_guidance.mission_file import (
        datum_from_parameters,
        limits_from_parameters,
        plan_mission_file,
    )

    said = []
    for name, spec in profile.nodes.items():
        if (spec.package, spec.executable) != PLANNER:
            continue
        params = node_parameters(spec, profile, run_dir)
        mission_file = str(params.get("mission_file") or "")
        if not mission_file:
            continue
        try:
            limits = limits_from_parameters(params)
            plan = plan_mission_file(mission_file, datum_from_parameters(params), limits)
        except (MissionError, ValueError, TypeError) as exc:
            raise MissionRefused(
                f"mission refused by the {name}: {exc} (mission_file {mission_file})"
            ) from exc
        said.append(
            f"mission {plan.name or mission_file!r}: {len(plan.lines)} lines, "
            f"{plan.length:.0f} m (planned as the {name} will plan it)"
        )
    return said
