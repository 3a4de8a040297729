"""Calibration from the data: each transducer's draft error from the three beams.

Design notes: ``docs/design/bathy.md``, section ``morvarid_bathy.calibrate``.
"""

from __future__ import annotations

import numpy as np

from . import qc as qcmod
from .pipeline import Soundings


def _line_axis(yaw) -> float:
    """The lines' axis (mod 180 deg) from headings: the doubled-angle mean, so that
    reciprocal lines agree instead of cancelling."""
    return 0.5 * float(np.arctan2(np.sin(2 * yaw).mean(), np.cos(2 * yaw).mean()))


def draft_errors(s: Soundings, lever_y, tolerance: float = 0.1, block: int = 50) -> dict:
    """{sounder: {"draft_correction_m", "sigma_m", "epochs"}}: add the correction to the
    sounder's draft in the vessel file. Uses the clean soundings only."""
    c = s.columns
    names = s.sounders
    if len(names) < 3:
        raise ValueError("draft calibration needs three sounders")
    per = []
    for k in range(len(names)):
        m = (c["sounder_index"] == k) & (c["flags"] == 0)
        order = np.argsort(c["ping_time"][m], kind="stable")
        per.append((c["ping_time"][m][order], c["depth"][m][order], c["yaw_deg"][m][order]))
    table = qcmod.epochs([per[1][0]] + [p[0] for p in per], tolerance)[:, 1:]
    ok = np.all(table >= 0, axis=1)
    tab = table[ok]
    if len(tab) < 2 * block:
        raise ValueError(f"too few common epochs ({len(tab)}) for a draft calibration")
    d = np.column_stack([per[j][1][tab[:, j]] for j in range(len(names))])
    # deviations from the epoch's mean: linear, so the slope terms of reciprocal lines
    # cancel in the average (a median would not)
    dev = d - d.mean(axis=1, keepdims=True)
    # the two headings of reciprocal lines weigh the same, however many epochs each has
    yaw = np.radians(per[1][2][tab[:, 1]])
    ref_yaw = _line_axis(yaw)
    fwd = np.cos(yaw - ref_yaw) >= 0
    if np.abs(np.cos(yaw - ref_yaw)).mean() < 0.5 or fwd.all() or not fwd.any():
        groups = [np.ones(len(dev), dtype=bool)]
    else:
        groups = [fwd, ~fwd]

    def balanced_mean(v):
        return float(np.mean([v[g].mean() for g in groups]))

    m = np.array([balanced_mean(dev[:, j]) for j in range(len(names))])
    ref = int(np.argsort(m)[len(m) // 2])  # the median sounder: most are right
    out = {}
    nb = len(dev) // block
    for j, name in enumerate(names):
        rel = dev[:, j] - dev[:, ref]
        means = rel[: nb * block].reshape(nb, block).mean(axis=1)
        out[name] = {
            "draft_correction_m": -balanced_mean(rel),
            "headings": len(groups),
            "sigma_m": float(means.std(ddof=1) / np.sqrt(nb)) if j != ref else 0.0,
            "relative_to": names[ref],
            "epochs": int(len(dev)),
            "lever_y_m": float(lever_y[j]),
        }
    return out


def latency_from_reciprocal_lines(
    s: Soundings,
    candidates=None,
    resolution: float = 0.5,
    min_nodes: int = 100,
) -> dict:
    """The latency error of the sounders from lines run both ways over a slope.

    A latency error dt places every sounding ``speed * dt`` along its track from where
    it was taken; over a seabed sloping along the lines the two directions then
    disagree, in opposite senses. For each candidate dt the soundings are moved back
    by ``speed * dt`` along their heading, gridded per direction at ``resolution`` and
    the mean squared difference of the two directions' node depths is taken; the
    minimum (refined by a parabola through its neighbours) is the correction to add to
    the vessel file's latencies. Its 1-sigma uncertainty is from the misfit's
    curvature, ``sqrt(2 var / (n J''))`` with n the common nodes taken as independent
    (optimistic where the along-track errors are correlated). Uses clean soundings.

    Measured on simulated surveys (test_bathy_calibrate): a 150 ms latency over a 10 %
    slope, six runs of one line, is recovered to 1 ms with a stated sigma of 2 ms;
    over a 5 % slope with four runs the estimate was 37 ms off against a stated 2 ms:
    run the patch test over a steep slope, and do not trust the sigma alone.
    """
    from .grid import GridSpec, weighted_grid

    c = s.columns
    m = (c["flags"] == 0) & np.isfinite(c["easting"])
    x, y, z = c["easting"][m], c["northing"][m], c["depth"][m]
    tvu, v = c["tvu95"][m], np.nan_to_num(c["speed"][m], nan=0.0)
    yaw = np.radians(c["yaw_deg"][m])
    # (the UTM grid is rotated by the convergence against the map's East, about 1.4
    # deg here: the shift direction is off by that, a 0.03 % effect on its length)
    ref = _line_axis(yaw)
    fwd = np.cos(yaw - ref) >= 0
    if fwd.all() or not fwd.any():
        raise ValueError("latency calibration needs lines run in both directions")
    cand = np.arange(-0.5, 0.5001, 0.01) if candidates is None else np.asarray(candidates)
    spec = GridSpec.covering(x, y, resolution, pad=2)
    hx, hy = np.cos(yaw), np.sin(yaw)
    misfit, nodes = [], []
    for dt in cand:
        xs, ys = x - v * dt * hx, y - v * dt * hy
        a = weighted_grid(xs[fwd], ys[fwd], z[fwd], tvu[fwd], spec)
        b = weighted_grid(xs[~fwd], ys[~fwd], z[~fwd], tvu[~fwd], spec)
        both = (a.count > 0) & (b.count > 0)
        d = (a.depth - b.depth)[both]
        misfit.append(float(np.mean(d * d)) if d.size else np.inf)
        nodes.append(int(d.size))
    misfit = np.asarray(misfit)
    i = int(np.argmin(misfit))
    if nodes[i] < min_nodes:
        raise ValueError(f"only {nodes[i]} nodes sounded in both directions (need {min_nodes})")
    if i == 0 or i == len(cand) - 1 or not np.isfinite(misfit[i]):
        raise ValueError("the latency misfit has no minimum inside the candidates")
    step = cand[i + 1] - cand[i]
    j0, j1, j2 = misfit[i - 1], misfit[i], misfit[i + 1]
    curv = (j0 - 2 * j1 + j2) / step**2
    shift = 0.5 * (j0 - j2) / (j0 - 2 * j1 + j2) * step if curv > 0 else 0.0
    best = float(cand[i] + shift)
    sigma = float(np.sqrt(2.0 * j1 / (nodes[i] * curv))) if curv > 0 and nodes[i] else float("nan")
    return {"latency_correction_s": best, "sigma_s": sigma, "nodes": nodes[i],
            "misfit_rms_m": float(np.sqrt(j1))}  # fmt: skip
