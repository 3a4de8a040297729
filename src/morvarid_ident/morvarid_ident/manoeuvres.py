"""Excitation manoeuvres as thrust laws (pure): what identification needs the boat to do.

Each is a ``Manoeuvre``: called as ``(t, state) -> (T_port, T_stbd)`` (N) at the
control rate, with a ``duration``. Differential thrust is the boat's only rudder, so
the ITTC zig-zag's rudder angle is a thrust difference here (``diff`` N):

- ``zigzag``: the 20/20 zig-zag (ITTC 7.5-04-02-01): turn one way until the heading is
  ``angle`` off the base course, then the other way, ``cycles`` times;
- ``turning_circles``: a full circle to port, then one to starboard;
- ``speed_steps``: symmetric thrust steps on a held heading;
- ``sequence``: manoeuvres one after another.
"""

from __future__ import annotations

import math
from collections.abc import Callable


class Manoeuvre:
    """A thrust law with state (``law(t, state)``) and a duration (s)."""

    def __init__(self, law: Callable, duration: float, name: str):
        self.law = law
        self.duration = float(duration)
        self.name = name

    def __call__(self, t: float, state) -> tuple[float, float]:
        return self.law(t, state)


def _hold(psi_d, psi, r, k_psi=60.0, k_r=200.0, limit=60.0):
    d = k_psi * (psi_d - psi) - k_r * r  # the yaw moment's thrust difference T_s - T_p
    return max(-limit, min(limit, d))


def zigzag(angle_deg=20.0, thrust=60.0, diff=110.0, cycles=3, duration=None) -> Manoeuvre:
    """The 20/20 zig-zag with differential thrust (``diff`` = T_s - T_p, N)."""
    a = math.radians(angle_deg)
    st = {"psi0": None, "sign": 1.0, "switches": 0}

    def law(t, s):
        psi = float(s[2])
        if st["psi0"] is None:
            st["psi0"] = psi
        dev = psi - st["psi0"]
        if st["sign"] > 0 and dev >= a or st["sign"] < 0 and dev <= -a:
            st["sign"] = -st["sign"]
            st["switches"] += 1
        d = st["sign"] * diff
        return thrust - 0.5 * d, thrust + 0.5 * d

    return Manoeuvre(
        law, duration or 25.0 * 2 * cycles + 10.0, f"zigzag {angle_deg:g}/{angle_deg:g}"
    )


def turning_circles(thrust=60.0, diff=110.0, duration=None) -> Manoeuvre:
    """A full circle to port (CCW; at most half the duration), then one to starboard."""
    st = {"psi0": None, "sign": 1.0}

    def law(t, s):
        psi = float(s[2])
        if st["psi0"] is None:
            st["psi0"] = psi
        # a full circle, or half the time for a hull that turns slowly, then the other way
        if st["sign"] > 0 and (psi - st["psi0"] >= 2 * math.pi or t >= 0.5 * total):
            st["sign"], st["psi0"] = -1.0, psi
        d = st["sign"] * diff
        return thrust - 0.5 * d, thrust + 0.5 * d

    total = duration or 150.0
    return Manoeuvre(law, total, "turning circles")


def speed_steps(levels=(30.0, 80.0, 120.0, 45.0), step=30.0) -> Manoeuvre:
    """Thrust steps (N per side) of ``step`` s each, the heading held by a PD law."""
    st = {"psi0": None}

    def law(t, s):
        if st["psi0"] is None:
            st["psi0"] = float(s[2])
        i = min(int(t // step), len(levels) - 1) if t >= 0 else 0
        d = _hold(st["psi0"], float(s[2]), float(s[5]))
        return levels[i] - 0.5 * d, levels[i] + 0.5 * d

    return Manoeuvre(law, step * len(levels), "speed steps")


def sequence(*parts: Manoeuvre) -> Manoeuvre:
    """The manoeuvres one after another (each sees time from its own start)."""
    starts, t = [], 0.0
    for m in parts:
        starts.append(t)
        t += m.duration

    def law(tt, s):
        for m, t0 in zip(reversed(parts), reversed(starts), strict=True):
            if tt >= t0:
                return m(tt - t0, s)
        return parts[0](tt, s)

    return Manoeuvre(law, t, " + ".join(m.name for m in parts))
