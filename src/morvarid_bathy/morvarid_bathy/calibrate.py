"""Calibration from the data: each transducer's draft error from the three beams.

At one ping epoch the three sounders see nearly the same seabed; a transducer whose
draft in the vessel file is wrong by e reads e shallower (deeper if negative) than the
others all the time. Per epoch the deviation of each sounder from the epoch's mean is
taken and averaged over the survey; an across-track slope adds ``slope * y`` to the
deviations with opposite signs on reciprocal lines, so a survey of lines in both
directions (or a flat bottom) averages it out. The result is relative: it is given
against the sounder whose mean deviation is the median of the three (most transducers
are assumed right); a draft error common to all three cannot be seen this way (a bar
check or the water level can).

Uncertainty: the deviations are correlated along the track (the seabed and the pose
move slowly), so the standard error comes from the means of blocks of ``block``
epochs: SD(block means) / sqrt(number of blocks).
"""

from __future__ import annotations

import numpy as np

from . import qc as qcmod
from .pipeline import Soundings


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
    ref_yaw = np.arctan2(np.sin(yaw).mean(), np.cos(yaw).mean())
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
