"""Simulated test cases with known truth (the tests' and ``bench/bench_ident.py``'s).

``TRUE_DIAGONAL``: Morvarid's eq 5 hull with every mass and damping off the defaults by
10-30 %; ``TRUE_COUPLED``: the coupled hull likewise, cross damping included. Bags come
from ``simbag``: a plain survey (the closed loop), the excitation sequence (speed steps,
a 20/20 zig-zag, turning circles both ways, a 10/10 zig-zag), and a survey with 2 deg of
thruster misalignment in a cross current. All simulated.
"""

from __future__ import annotations

import math
from dataclasses import replace

from morvarid_model.environment import CALM, EnvironmentParams
from morvarid_model.params import MORVARID, MORVARID_COUPLED, HullParams
from morvarid_model.thrusters import THRUSTERS_150N, ThrusterParams

from . import manoeuvres as mn
from . import simbag

FACTORS = {"m11": 1.2, "m22": 0.8, "m33": 1.25, "du": 1.3, "dv": 0.75, "dr": 1.2,
           "du2": 0.8, "dv2": 1.25, "dr2": 0.7, "du3": 1.1, "dv3": 0.9, "dr3": 1.3,
           "dvr": 1.3, "drv": 0.8}  # fmt: skip


def perturbed(base: HullParams, name: str) -> HullParams:
    return replace(base, name=name, **{k: getattr(base, k) * f for k, f in FACTORS.items()})


TRUE_DIAGONAL = perturbed(MORVARID, "true_diagonal")
TRUE_COUPLED = perturbed(MORVARID_COUPLED, "true_coupled")
# waves and gusts: a disturbance the model does not have (the fit's process noise)
SEA = EnvironmentParams(wave_force=5.0, wave_moment=3.0, seed=3)
MISALIGNED = replace(THRUSTERS_150N, misalignment=math.radians(2.0))
CROSS_CURRENT = replace(SEA, current_north=-0.15)  # across the East-West lines


def _area():
    from morvarid_guidance.mission import Mission

    return Mission(corners=((0, 0), (150, 0), (150, 60), (0, 60)), line_spacing=25.0, frame="enu")


AREA = _area()  # the survey's area (ENU m) the planner's excitation missions are centred in


def excitation() -> mn.Manoeuvre:
    return mn.sequence(mn.speed_steps(), mn.zigzag(diff=110.0), mn.turning_circles(diff=110.0),
                       mn.zigzag(angle_deg=10.0, diff=80.0))  # fmt: skip


def coupled_excitation() -> mn.Manoeuvre:
    """The excitation plus turning circles at a second speed (100 N a side) and a pivot
    turn (thrust opposite on the two sides, 0 mean): the yaw without the surge speed
    whose Coriolis force m11 u r hides the cross damping Y_r (``dvr``)."""
    return mn.sequence(excitation(), mn.turning_circles(thrust=100.0, diff=90.0),
                       mn.turning_circles(thrust=0.0, diff=100.0, duration=100.0))  # fmt: skip


def validation() -> mn.Manoeuvre:
    """A different manoeuvre for resim and the EKF (not the one identified from)."""
    return mn.sequence(mn.speed_steps(levels=(50.0, 90.0), step=20.0),
                       mn.zigzag(angle_deg=15.0, diff=90.0, cycles=2))  # fmt: skip


def write(path, kind: str, hull: HullParams, seed: int = 1) -> dict:
    """Write one simulated bag: ``survey``, ``excitation``, ``coupled_excitation``,
    ``validation`` (in the sea), ``calm_validation`` (no sea), ``misaligned_survey``, or the planner's ``zigzag_mission`` / ``circles_mission`` in
    ``AREA`` (closed loop); returns its truth (``simbag.truth_meta``)."""
    thr: ThrusterParams = THRUSTERS_150N
    env = SEA
    if kind == "survey":
        t, s, c = simbag.record_survey(hull, thr, env)
    elif kind == "misaligned_survey":
        thr, env = MISALIGNED, CROSS_CURRENT
        t, s, c = simbag.record_survey(hull, thr, env)
    elif kind in ("zigzag_mission", "circles_mission"):
        from morvarid_guidance.planner import excitation_plan

        plan = excitation_plan(AREA, kind.split("_")[0])
        t, s, c = simbag.record_plan(plan, hull, thr, env)
    elif kind in ("excitation", "validation", "coupled_excitation", "calm_validation"):
        m = {"excitation": excitation, "coupled_excitation": coupled_excitation}.get(
            kind, validation
        )()
        env = CALM if kind == "calm_validation" else env
        t, s, c = simbag.record_manoeuvre(m, hull, thr, env)
    else:
        raise ValueError(f"unknown bag kind {kind!r}")
    meta = simbag.truth_meta(hull, thr, env)
    simbag.write_bag(path, t, s, c, seed=seed, meta=meta)
    return meta
