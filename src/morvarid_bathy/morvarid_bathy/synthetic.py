"""A SIMULATED single-beam survey with a known seabed, for tests and benchmarks.

Straight lines (West->East, East->West...) over a seabed function; the sounders see
the true depth under their transducer at the true ping time, plus noise drawn from
the vessel file's own sounder budget; the pose handed to the chain is the truth plus
a position error of the given sigma (what an EKF's covariance would say). Optional
injected errors: a sounder latency (the stamp is late by it), a sound-speed error (the
sounder's set speed differs from the water's), a draft bias per transducer, spikes.
With ``sounder`` (``morvarid_model.sounder.SounderErrors``, the simulator's own error
model) each ping is drawn by that model instead: footprint, a + b d noise, latency,
spikes, double echoes, dropouts (the truth then says which ping had which).
Everything it makes is simulated.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from morvarid_model import sounder as sounder_model

from .georef import PoseSeries, rotate
from .pipeline import SurveyData
from .vessel import VesselConfig


def shelf(x, y):
    """Default seabed: 6 m at the origin, 2 % deeper to the North, a gentle bump."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    return 6.0 + 0.02 * y + 0.4 * np.exp(-((x - 60.0) ** 2 + (y - 20.0) ** 2) / (2 * 15.0**2))


@dataclass
class SyntheticSurvey:
    seabed: Callable = shelf
    lines: int = 3
    line_length: float = 150.0
    line_spacing: float = 25.0
    speed: float = 1.1
    ping_rate: float = 5.0
    pose_rate: float = 20.0
    position_sigma: float = 0.3  # m per axis: the error of the pose handed to the chain
    seed: int = 1
    latency: dict[str, float] = field(default_factory=dict)  # true latency per sounder
    draft_bias: dict[str, float] = field(default_factory=dict)  # true draft - file's draft
    water_sound_speed: float = float("nan")  # nan: the sounder's set speed is right
    spike_rate: float = 0.0
    spike_size: float = 1.0
    sounder: sounder_model.SounderErrors | None = None  # the simulator's error model
    cross_lines: int = 0  # tie lines North-South across the main lines, evenly spaced

    def make(self, vessel: VesselConfig) -> tuple[SurveyData, dict]:
        """(the chain's input, the truth: per sounder true x, y, depth at each ping)."""
        rng = np.random.default_rng(self.seed)
        # the track: lines joined by instant turns (enough for the chain's tests)
        segs = []
        t0 = 0.0
        for k in range(self.lines):
            n = int(self.line_length / self.speed * self.pose_rate) + 1
            s = np.linspace(0.0, self.line_length, n)
            east = s if k % 2 == 0 else self.line_length - s
            north = np.full(n, k * self.line_spacing)
            yaw = np.full(n, 0.0 if k % 2 == 0 else np.pi)
            t = t0 + s / self.speed
            segs.append((t, east, north, yaw))
            t0 = t[-1] + 30.0  # the turn: no pose, no pings
        span = (self.lines - 1) * self.line_spacing
        for k in range(self.cross_lines):
            n = int((span + 20.0) / self.speed * self.pose_rate) + 1
            s = np.linspace(-10.0, span + 10.0, n)
            east = np.full(n, self.line_length * (k + 1) / (self.cross_lines + 1))
            north = s if k % 2 == 0 else span - s
            yaw = np.full(n, np.pi / 2 if k % 2 == 0 else -np.pi / 2)
            t = t0 + (s - s[0]) / self.speed
            segs.append((t, east, north, yaw))
            t0 = t[-1] + 30.0
        t = np.concatenate([a[0] for a in segs])
        x = np.concatenate([a[1] for a in segs])
        y = np.concatenate([a[2] for a in segs])
        yaw = np.concatenate([a[3] for a in segs])
        # a smooth position error (a Gauss-Markov walk of ~position_sigma)
        ex = _markov(rng, len(t), self.position_sigma, 100)
        ey = _markov(rng, len(t), self.position_sigma, 100)
        var = np.full(len(t), self.position_sigma**2)
        pose = PoseSeries(t=t, x=x + ex, y=y + ey, yaw=yaw, var_x=var, var_y=var,
                          cov_xy=np.zeros(len(t)), var_yaw=np.full(len(t), 1e-4),
                          speed=np.full(len(t), self.speed))  # fmt: skip
        truth_pose = PoseSeries(t=t, x=x, y=y, yaw=yaw)
        pings, truth = {}, {}
        ref = np.asarray(vessel.reference_lever_arm())
        ping_t = np.concatenate([np.arange(a[0][0], a[0][-1], 1.0 / self.ping_rate) for a in segs])
        gross = np.random.default_rng([self.seed, 7])
        for tr in vessel.transducers:
            lat_true = self.latency.get(tr.name, self.sounder.latency if self.sounder else 0.0)
            p = truth_pose.at(ping_t)
            v = rotate(np.asarray(tr.lever_arm) - ref, p["yaw"])
            tx, ty = p["x"] + v[:, 0], p["y"] + v[:, 1]
            depth = self.seabed(tx, ty)  # below the water surface
            draft_true = tr.draft + self.draft_bias.get(tr.name, 0.0)
            below = depth - draft_true
            events = np.full(len(below), "ok", dtype=object)
            rx, ry = tx, ty  # where the return came from
            if self.sounder is not None:
                w = rng.standard_normal(len(below))
                got = [sounder_model.ping(self.seabed, x, y, draft_true, self.sounder, wi, gross)
                       for x, y, wi in zip(tx, ty, w, strict=True)]  # fmt: skip
                below = np.array([g[0] for g in got])
                events = np.array([g[1] for g in got], dtype=object)
                rx, ry = np.array([g[2] for g in got]), np.array([g[3] for g in got])
            c_w = self.water_sound_speed
            raw = below * (tr.set_sound_speed / c_w) if np.isfinite(c_w) else below.copy()
            if self.sounder is None:
                noise = np.sqrt(tr.sigma_a**2 + (tr.sigma_b * below) ** 2) * rng.standard_normal(
                    len(raw)
                )
                raw = raw + noise
            if self.spike_rate > 0:
                hit = rng.random(len(raw)) < self.spike_rate
                raw = np.where(hit, raw + self.spike_size * rng.choice([-1, 1], len(raw)), raw)
            keep = np.isfinite(raw)  # a dropout: the driver publishes nothing
            pings[tr.name] = (ping_t[keep] + lat_true, raw[keep] + tr.published_offset)
            truth[tr.name] = {"t": ping_t[keep], "x": tx[keep], "y": ty[keep],
                              "depth": depth[keep], "event": events[keep],
                              "return_x": rx[keep], "return_y": ry[keep]}  # fmt: skip
        data = SurveyData(pings=pings, pose=pose, simulated=True, source="synthetic (simulated)")
        return data, truth


def _markov(rng, n: int, sigma: float, tau_samples: float) -> np.ndarray:
    a = np.exp(-1.0 / tau_samples)
    w = rng.standard_normal(n) * sigma * np.sqrt(1 - a * a)
    out = np.empty(n)
    acc = rng.standard_normal() * sigma
    for i in range(n):
        acc = a * acc + w[i]
        out[i] = acc
    return out
