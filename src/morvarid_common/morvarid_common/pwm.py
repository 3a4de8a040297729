"""Thrust (N) <-> PWM pulse width (us) through a thruster's calibration table (pure).

A calibration file (YAML; ``config/thruster_default.yaml`` of this package is the labelled default)
holds ``points``: [pulse width us, thrust N] pairs with the pulse widths increasing and
the thrust non-decreasing, zero over the ESC's dead band around ``neutral_us``, and
``measured`` (false for a default). Between points the curve is linear; outside the
table it is held at the end values.

Design notes: ``docs/design/common.md``, section ``morvarid_common.pwm``.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from pathlib import Path

import yaml


@dataclass(frozen=True)
class Calibration:
    name: str
    measured: bool
    neutral_us: int
    points: tuple  # ((us, N), ...)


def load_calibration(path: str | Path) -> Calibration:
    """Read and check a calibration file; ValueError with the file name if it is bad."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"{path}: cannot read the thruster calibration: {exc}") from exc
    if not isinstance(data, dict) or not isinstance(data.get("points"), list):
        raise ValueError(f"{path}: a calibration has a 'points' list of [us, N]")
    try:
        pts = tuple((int(p[0]), float(p[1])) for p in data["points"])
        neutral = int(data.get("neutral_us", 1500))
    except (TypeError, ValueError, IndexError) as exc:
        raise ValueError(f"{path}: points must be [us, N] pairs: {exc}") from exc
    cal = Calibration(
        str(data.get("name", path.stem)), bool(data.get("measured", False)), neutral, pts
    )
    check(cal, str(path))
    return cal


def check(cal: Calibration, where: str = "calibration") -> None:
    pts = cal.points
    if len(pts) < 4:
        raise ValueError(f"{where}: at least 4 points needed")
    for (u0, f0), (u1, f1) in zip(pts, pts[1:], strict=False):
        if not u1 > u0:
            raise ValueError(f"{where}: pulse widths must increase ({u0} then {u1})")
        if not f1 >= f0:
            raise ValueError(f"{where}: thrust must not decrease ({f0} at {u0}, {f1} at {u1})")
    if any(not math.isfinite(f) for _, f in pts):
        raise ValueError(f"{where}: non-finite thrust")
    if not pts[0][0] < cal.neutral_us < pts[-1][0]:
        raise ValueError(f"{where}: neutral_us {cal.neutral_us} outside the table")
    if not (pts[0][1] < 0.0 < pts[-1][1]):
        raise ValueError(f"{where}: the table needs thrust astern (< 0) and ahead (> 0)")
    if abs(_interp(pts, cal.neutral_us)) > 1e-9:
        raise ValueError(f"{where}: thrust at neutral_us {cal.neutral_us} is not zero")


def _interp(pts, u: float) -> float:
    us = [p[0] for p in pts]
    if u <= us[0]:
        return pts[0][1]
    if u >= us[-1]:
        return pts[-1][1]
    i = bisect.bisect_right(us, u)
    (u0, f0), (u1, f1) = pts[i - 1], pts[i]
    return f0 + (f1 - f0) * (u - u0) / (u1 - u0)


class ThrusterCurve:
    """One thruster's thrust <-> pulse mapping (module doc)."""

    def __init__(self, cal: Calibration, reverse: bool = False, min_thrust: float = 0.5):
        check(cal)
        if not (math.isfinite(min_thrust) and min_thrust >= 0):
            raise ValueError(f"min_thrust must be >= 0, got {min_thrust}")
        self.cal = cal
        self.reverse = bool(reverse)
        self.min_thrust = float(min_thrust)
        self.neutral = cal.neutral_us
        pts = cal.points
        # ahead branch: from the last zero-thrust point above neutral up; astern: mirrored
        ahead = [p for p in pts if p[0] >= cal.neutral_us]
        k = max(i for i, p in enumerate(ahead) if p[1] <= 0.0)
        self._ahead = ahead[k:]  # thrust strictly increasing from 0
        astern = [p for p in pts if p[0] <= cal.neutral_us][::-1]
        k = max(i for i, p in enumerate(astern) if p[1] >= 0.0)
        self._astern = astern[k:]  # thrust strictly decreasing from 0, pulses decreasing
        self.max_ahead = pts[-1][1]
        self.max_astern = pts[0][1]

    def pwm(self, thrust: float) -> int:
        """Pulse width (us) for ``thrust`` (N); non-finite or tiny -> neutral."""
        if not math.isfinite(thrust) or abs(thrust) < self.min_thrust or thrust == 0.0:
            return self.neutral
        branch = self._ahead if thrust > 0 else self._astern
        a = abs(thrust)
        u = branch[-1][0]
        for (u0, f0), (u1, f1) in zip(branch, branch[1:], strict=False):
            if abs(f1) >= a:
                u = u0 + (u1 - u0) * (a - abs(f0)) / (abs(f1) - abs(f0))
                break
        p = int(math.floor(u + 0.5)) if thrust > 0 else int(math.ceil(u - 0.5))
        # never round back into the dead band: the first pulse that moves the motor
        edge = branch[0][0]
        if thrust > 0 and p <= edge:
            p = edge + 1
        elif thrust < 0 and p >= edge:
            p = edge - 1
        return 2 * self.neutral - p if self.reverse else p

    def thrust(self, pwm: float) -> float:
        """Thrust (N) the thruster makes at pulse width ``pwm`` (reverse undone)."""
        if self.reverse:
            pwm = 2 * self.neutral - pwm
        return _interp(self.cal.points, pwm)


def default_calibration_path() -> Path:
    """``morvarid_common/config/thruster_default.yaml``: a labelled default, not a measurement."""
    from .paths import share_dir

    return share_dir("morvarid_common") / "config" / "thruster_default.yaml"
