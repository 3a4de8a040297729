"""Survey lines found in the soundings: their spacing, the default grid resolution, and
the main-line minus cross-line differences at the crossings.

Design notes: ``docs/design/bathy.md``, section ``morvarid_bathy.lines``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from . import s44
from .surface import segment_lines


def _axial(deg):
    return np.mod(deg, 180.0)


def line_table(t, x, y, yaw_deg) -> tuple[np.ndarray, list[dict]]:
    """(line number per sounding, [{line, n, start, end, bearing, length, cross}])."""
    line = segment_lines(t, x, y, yaw_deg)
    rows = []
    for k in sorted(set(int(v) for v in line if v >= 0)):
        m = np.flatnonzero(line == k)
        m = m[np.argsort(np.asarray(t)[m], kind="stable")]
        a = np.array([x[m[0]], y[m[0]]])
        b = np.array([x[m[-1]], y[m[-1]]])
        ang = math.degrees(math.atan2(b[1] - a[1], b[0] - a[0]))
        rows.append({"line": k, "n": int(len(m)), "start": a, "end": b,
                     "bearing": float(_axial(ang)), "length": float(np.hypot(*(b - a)))})  # fmt: skip
    if rows:
        # the main direction: the bearing (mod 180) with the most line length within 45 deg
        def near(b1, b2):
            return abs((b1 - b2 + 90.0) % 180.0 - 90.0) <= 45.0

        main = max(
            rows, key=lambda r: sum(q["length"] for q in rows if near(q["bearing"], r["bearing"]))
        )
        for r in rows:
            r["cross"] = not near(r["bearing"], main["bearing"])
    return line, rows


def line_spacing(rows: list[dict]) -> float:
    main = [r for r in rows if not r["cross"]]
    if len(main) < 2:
        return float("nan")
    out = []
    for r in main:
        d = (r["end"] - r["start"]) / max(r["length"], 1e-9)
        nrm = np.array([-d[1], d[0]])
        c = 0.5 * (r["start"] + r["end"])
        dist = [abs(float((0.5 * (q["start"] + q["end"]) - c) @ nrm)) for q in main if q is not r]
        dist = [v for v in dist if v > 1.0]
        if dist:
            out.append(min(dist))
    return float(np.median(out)) if out else float("nan")


def ping_spacing(x, y, t, sounder, line) -> float:
    steps = []
    for k in set(int(v) for v in line if v >= 0):
        for s in set(int(v) for v in sounder[line == k]):
            m = np.flatnonzero((line == k) & (sounder == s))
            m = m[np.argsort(t[m], kind="stable")]
            if len(m) > 1:
                steps.append(np.hypot(np.diff(x[m]), np.diff(y[m])))
    return float(np.median(np.concatenate(steps))) if steps else float("nan")


def nice_up(v: float) -> float:
    """The smallest of 1, 2, 2.5, 5 x 10^k (and 0.5) that is >= v."""
    k = math.floor(math.log10(v))
    for m in (1.0, 2.0, 2.5, 5.0, 10.0):
        if m * 10**k >= v * (1 - 1e-9):
            return float(m * 10**k)
    return float(10 ** (k + 1))


def default_resolution(t, x, y, yaw_deg, sounder, footprint_diameter: float) -> dict:
    """The grid resolution from the line spacing and the ping density (module doc)."""
    t, x, y, sounder = (np.asarray(a) for a in (t, x, y, sounder))
    line, rows = line_table(t, x, y, yaw_deg)
    sp = line_spacing(rows)
    ds = ping_spacing(x, y, t, sounder, line)
    parts = [5.0 * ds, sp / 12.5, float(footprint_diameter)]
    need = max([v for v in parts if np.isfinite(v) and v > 0] or [2.0])
    return {
        "resolution_m": nice_up(need),
        "line_spacing_m": sp,
        "ping_spacing_m": ds,
        "footprint_diameter_m": float(footprint_diameter),
        "rule": "nice_up(max(5 ping spacing, line spacing / 12.5, footprint diameter))",
    }


def crossings(t, x, y, yaw_deg, z, tvu95, radius: float = 1.0) -> dict:
    """Main-line minus cross-line differences at every crossing (module doc)."""
    t, x, y, z, tvu95 = (np.asarray(a, float) for a in (t, x, y, z, tvu95))
    line, rows = line_table(t, x, y, yaw_deg)
    cross = [r["line"] for r in rows if r["cross"]]
    main = [r["line"] for r in rows if not r["cross"]]
    order_1a = s44.order("1a")
    per, all_d, all_in, all_own = [], [], [], []
    for mk in main:
        mm = np.flatnonzero(line == mk)
        tree = cKDTree(np.column_stack([x[mm], y[mm]]))
        for ck in cross:
            cm = np.flatnonzero(line == ck)
            hits = tree.query_ball_point(np.column_stack([x[cm], y[cm]]), radius)
            d, within, own = [], [], []
            for i, h in zip(cm, hits, strict=True):
                if not h:
                    continue
                j = mm[np.asarray(h)]
                diff = float(np.mean(z[j]) - z[i])
                d.append(diff)
                within.append(abs(diff) <= math.sqrt(2.0) * float(order_1a.tvu(z[i])))
                own.append(abs(diff) <= math.hypot(float(np.mean(tvu95[j])), tvu95[i]))
            if d:
                per.append({"main_line": mk, "cross_line": ck, "soundings": len(d),
                            "mean_m": float(np.mean(d)), "sd_m": float(np.std(d)),
                            "share_within_sqrt2_tvu_1a": float(np.mean(within)),
                            "share_within_own_tvu": float(np.mean(own))})  # fmt: skip
                all_d += d
                all_in += within
                all_own += own
    out = {"main_lines": len(main), "cross_lines": len(cross), "radius_m": radius,
           "crossings": per, "soundings": len(all_d)}  # fmt: skip
    if all_d:
        out |= {"mean_m": float(np.mean(all_d)), "sd_m": float(np.std(all_d)),
                "share_within_sqrt2_tvu_1a": float(np.mean(all_in)),
                "share_within_own_tvu": float(np.mean(all_own))}  # fmt: skip
    return out
