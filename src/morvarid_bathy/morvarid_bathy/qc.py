"""Quality flags of soundings: each a bit with its reason; nothing is ever deleted.

Design notes: ``docs/design/bathy.md``, section ``morvarid_bathy.qc``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FLAGS = {
    "range": 1,
    "no_pose": 2,
    "pose_cov": 4,
    "gnss": 8,
    "spike": 16,
    "double_echo": 32,
    "disagree": 64,
    "no_water_level": 128,
    "no_sound_speed": 256,
}


@dataclass(frozen=True)
class QcConfig:
    window: int = 11  # soundings in the along-track running median (odd)
    k_spike: float = 2.0  # spike beyond k * TVU95 from the running median
    double_echo_band: tuple[float, float] = (1.85, 2.15)
    k_disagree: float = 2.0
    epoch_tolerance: float = 0.1  # s: soundings of different sounders in one epoch
    max_pose_gap: float = 1.0  # s
    max_pose_sigma: float = 2.0  # m, 1 sigma per axis
    max_fix_age: float = 2.0  # s

    def validate(self) -> None:
        if self.window < 3 or self.window % 2 == 0:
            raise ValueError("qc.window must be an odd number >= 3")
        if not (self.k_spike > 0 and self.k_disagree > 0):
            raise ValueError("qc.k_spike and qc.k_disagree must be > 0")
        lo, hi = self.double_echo_band
        if not 1.0 < lo < hi:
            raise ValueError("qc.double_echo_band must be (lo, hi) with 1 < lo < hi")
        for name in ("epoch_tolerance", "max_pose_gap", "max_pose_sigma", "max_fix_age"):
            if not getattr(self, name) > 0:
                raise ValueError(f"qc.{name} must be > 0")


def reasons(flags) -> list[str]:
    """'+'-joined flag names of each sounding ('' when clean)."""
    f = np.asarray(flags, dtype=np.int64)
    out = []
    for v in f:
        out.append("+".join(name for name, bit in FLAGS.items() if v & bit))
    return out


def running_median(values, window: int) -> np.ndarray:
    """Centred running median of a 1-D series, ignoring nan (edges: the window shrinks
    to the available samples)."""
    v = np.asarray(values, dtype=float)
    n = len(v)
    if n == 0:
        return v.copy()
    h = window // 2
    padded = np.concatenate([np.full(h, np.nan), v, np.full(h, np.nan)])
    win = np.lib.stride_tricks.sliding_window_view(padded, window)
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nanmedian(win, axis=1)


def along_track(depth, tvu, usable, cfg: QcConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(spike flags, double-echo flags, running median) of one sounder's time-ordered
    soundings; ``usable`` marks the ones the median may use."""
    d = np.asarray(depth, dtype=float)
    med = running_median(np.where(usable, d, np.nan), cfg.window)
    lo, hi = cfg.double_echo_band
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = d / med
        double = usable & (ratio >= lo) & (ratio <= hi)
        spike = usable & ~double & (np.abs(d - med) > cfg.k_spike * np.asarray(tvu, float))
    return spike, double, med


def epochs(times_by_sounder: list[np.ndarray], tolerance: float):
    """Group soundings of several sounders into ping epochs.

    Returns, for the first sounder's soundings, the index of the nearest sounding of
    every sounder within ``tolerance`` s (-1 when none): an (N0, S) int array."""
    t0 = np.asarray(times_by_sounder[0], dtype=float)
    out = np.full((len(t0), len(times_by_sounder)), -1, dtype=np.int64)
    for j, ts in enumerate(times_by_sounder):
        ts = np.asarray(ts, dtype=float)
        if len(ts) == 0:
            continue
        i = np.clip(np.searchsorted(ts, t0), 1, max(len(ts) - 1, 1))
        cand = np.stack([np.clip(i - 1, 0, len(ts) - 1), np.clip(i, 0, len(ts) - 1)], axis=1)
        dt = np.abs(ts[cand] - t0[:, None])
        best = cand[np.arange(len(t0)), np.argmin(dt, axis=1)]
        ok = np.abs(ts[best] - t0) <= tolerance
        out[:, j] = np.where(ok, best, -1)
    return out


def disagreement(depths, tvus, usable, lever_y, slope, cfg: QcConfig):
    """Flags of an epoch table: ``depths``/``tvus``/``usable`` are (N, S) arrays of the
    S sounders' soundings of N epochs, ``lever_y`` the sounders' across-track lever
    arms, ``slope`` the local across-track slope per epoch (depth gain per m to port).

    Returns the (N, S) disagreement flags and residuals (m)."""
    d = np.asarray(depths, dtype=float)
    y = np.asarray(lever_y, dtype=float)[None, :]
    s = np.nan_to_num(np.asarray(slope, dtype=float), nan=0.0)[:, None]
    detr = np.where(usable, d - s * y, np.nan)
    n_ok = np.sum(usable, axis=1)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        med = np.nanmedian(detr, axis=1)
    resid = detr - med[:, None]
    flag = usable & (n_ok[:, None] >= 3) & (np.abs(resid) > cfg.k_disagree * np.asarray(tvus))
    return flag, resid
