"""IHO S-44 Edition 6.0.0 (2020), Table 1: the survey orders' limits, in one place.

TVU(d) = sqrt(a^2 + (b d)^2) at 95 % confidence; THU = c + k d at 95 %. The numbers are
Table 1's (they match NOAA bathycube's ``get_iho_limits``). 95 % confidence is 1.96
sigma for a one-dimensional normal error (vertical) and 2.45 sigma for a circular
two-dimensional one (horizontal: sqrt(chi2_2(0.95)) = 2.4477).

Coverage (bathymetric coverage of the area): 100 % for Exclusive, Special and 1a; 5 %
for 1b and 2. A node counts as gridded data when it holds at least 5 soundings; the
gridding annex asks that for 95 % of the nodes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

K_VERTICAL_95 = 1.96
K_HORIZONTAL_95 = math.sqrt(-2.0 * math.log(0.05))  # 2.4477: chi2 with 2 dof at 95 %
MIN_SOUNDINGS_PER_NODE = 5
NODE_SHARE = 0.95


@dataclass(frozen=True)
class Order:
    name: str
    tvu_a: float  # m
    tvu_b: float  # fraction of depth
    thu_c: float  # m
    thu_k: float  # fraction of depth
    coverage: float  # fraction of the area that must be insonified

    def tvu(self, depth) -> np.ndarray:
        d = np.asarray(depth, dtype=float)
        return np.sqrt(self.tvu_a**2 + (self.tvu_b * d) ** 2)

    def thu(self, depth) -> np.ndarray:
        d = np.asarray(depth, dtype=float)
        return self.thu_c + self.thu_k * d


# strictest first
ORDERS: tuple[Order, ...] = (
    Order("Exclusive", 0.15, 0.0075, 1.0, 0.0, 1.0),
    Order("Special", 0.25, 0.0075, 2.0, 0.0, 1.0),
    Order("1a", 0.5, 0.013, 5.0, 0.05, 1.0),
    Order("1b", 0.5, 0.013, 5.0, 0.05, 0.05),
    Order("2", 1.0, 0.023, 20.0, 0.10, 0.05),
)
BY_NAME = {o.name: o for o in ORDERS}


def order(name: str) -> Order:
    try:
        return BY_NAME[name]
    except KeyError:
        raise KeyError(f"no S-44 order {name!r} (orders: {', '.join(BY_NAME)})") from None


def vertical_95(sigma) -> np.ndarray:
    """1-sigma vertical uncertainty -> 95 % (S-44 TVU)."""
    return K_VERTICAL_95 * np.asarray(sigma, dtype=float)


def horizontal_95(sigma) -> np.ndarray:
    """1-sigma per-axis (circular) horizontal uncertainty -> 95 % (S-44 THU)."""
    return K_HORIZONTAL_95 * np.asarray(sigma, dtype=float)


def shares(depth, tvu95, thu95, valid=None) -> dict[str, dict[str, float]]:
    """Per order, the share of soundings whose own TVU / THU is within its limit."""
    d = np.asarray(depth, dtype=float)
    tv = np.asarray(tvu95, dtype=float)
    th = np.asarray(thu95, dtype=float)
    m = np.isfinite(d) & np.isfinite(tv) & np.isfinite(th)
    if valid is not None:
        m &= np.asarray(valid, dtype=bool)
    n = int(m.sum())
    out = {}
    for o in ORDERS:
        if n == 0:
            out[o.name] = {"tvu": float("nan"), "thu": float("nan"), "both": float("nan")}
            continue
        ok_v = tv[m] <= o.tvu(d[m])
        ok_h = th[m] <= o.thu(d[m])
        out[o.name] = {
            "tvu": float(ok_v.mean()),
            "thu": float(ok_h.mean()),
            "both": float((ok_v & ok_h).mean()),
        }
    return out


def order_met(share: dict[str, dict[str, float]], key: str, level: float = 0.95) -> str | None:
    """The strictest order whose ``key`` share (tvu, thu or both) is >= ``level``."""
    for o in ORDERS:
        v = share.get(o.name, {}).get(key, float("nan"))
        if np.isfinite(v) and v >= level:
            return o.name
    return None
