"""A spec's points: each task to run, with a stable id and its own seed.

``expand(spec)`` lists the points in a fixed order (grid: the parameters' product in
the spec's key order, replicates innermost; random: ``samples`` draws, each from its own
``numpy.random.SeedSequence([campaign seed, draw])``). A point's ``id`` is the SHA-256
of its canonical JSON (task, varied and fixed parameters, replicate, campaign seed), so
the same spec gives the same ids on any machine and a changed spec never reuses a stored
result; its ``seed`` (the scenario's sensor, GNSS-bias and wave draws) derives from the
same hash, not from the point's place in the list or the worker that runs it.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .spec import CURRENT_POLAR, CampaignSpec

SWEEP_TASK = "closed_loop"
GRAPH_TASK = "graph"  # a sampled sweep point again, through morvarid launch sim


@dataclass(frozen=True)
class Point:
    index: int
    id: str
    task: str
    params: dict[str, Any]  # what the table shows: varied parameters (+ replicate, bag)
    args: dict[str, Any]  # what the task gets: params + fixed + seed (+ paths)
    seed: int

    def to_dict(self) -> dict:
        return {
            "index": self.index,
            "id": self.id,
            "task": self.task,
            "params": self.params,
            "args": self.args,
            "seed": self.seed,
        }


def canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def digest(obj: Any) -> str:
    return hashlib.sha256(canonical(obj).encode()).hexdigest()


def point_seed(h: str) -> int:
    """A point's seed from its hash: 31 bits (every numpy/stdlib generator takes it)."""
    return int(h[:8], 16) & 0x7FFFFFFF


def _draw(rng: np.random.Generator, v: Any) -> Any:
    if isinstance(v, list):
        v = {"choice": v}
    if "uniform" in v:
        lo, hi = v["uniform"]
        return float(rng.uniform(lo, hi))
    choice = v["choice"]
    x = choice[int(rng.integers(len(choice)))]
    return x.item() if hasattr(x, "item") else x


def _combinations(spec: CampaignSpec) -> list[dict]:
    sw = spec.sweep
    names = list(sw.parameters)
    if sw.mode == "grid":
        return [
            dict(zip(names, vals, strict=True))
            for vals in itertools.product(*sw.parameters.values())
        ]
    out = []
    for k in range(sw.samples):
        rng = np.random.default_rng(np.random.SeedSequence([spec.seed, k]))
        out.append({n: _draw(rng, sw.parameters[n]) for n in names})
    return out


def scenario_args(params: dict, fixed: dict) -> dict:
    """The scenario fields of a point: the polar current turned into east/north."""
    a = {**fixed, **params}
    a.pop("replicate", None)
    if any(k in a for k in CURRENT_POLAR):
        speed = float(a.pop("current_speed", 0.0))
        toward = math.radians(float(a.pop("current_direction_deg", 0.0)))  # cw from North
        a["current_east"] = speed * math.sin(toward)
        a["current_north"] = speed * math.cos(toward)
    return a


def _mission_text(fixed: dict, base: Path) -> dict:
    """A mission file named in ``fixed`` read here, so a worker (a Ray node) needs no file."""
    from morvarid_ekf.scenario import FIELD_MISSION
    from morvarid_guidance.mission_file import resolve_mission_file

    m = fixed.get("mission", FIELD_MISSION)
    if not isinstance(m, str) or "\n" in m:
        return fixed

    p = Path(m) if Path(m).is_absolute() else base / m
    path = p if p.exists() else resolve_mission_file(m)
    return {**fixed, "mission": path.read_text()}


def expand(spec: CampaignSpec) -> list[Point]:
    """Every point of ``spec``, in order."""
    points = []
    base = Path(spec.base_dir)
    if spec.kind == "sweep":
        sw = spec.sweep
        fixed = _mission_text(sw.fixed, base)
        for combo in _combinations(spec):
            for rep in range(sw.replicates):
                params = {**combo, "replicate": rep}
                h = digest(
                    {"task": SWEEP_TASK, "params": params, "fixed": fixed, "seed": spec.seed}
                )
                seed = point_seed(h)
                args = {**scenario_args(params, fixed), "seed": seed}
                points.append(Point(len(points), h[:16], SWEEP_TASK, params, args, seed))
        # the graph sample: the first graph_sample points by id (a stable choice)
        for p in sorted(points, key=lambda q: q.id)[: sw.graph_sample]:
            h = digest({"task": GRAPH_TASK, "of": p.id, "speedup": sw.graph_speedup})
            params = {**p.params, "of": p.id}
            args = {**p.args, "speedup": sw.graph_speedup}
            points.append(Point(len(points), h[:16], GRAPH_TASK, params, args, p.seed))
        return points
    for job in spec.jobs:
        params = {
            "bag": ",".join(job.bags),
            **{f"opt_{k}": v for k, v in sorted(job.options.items())},
        }
        h = digest(
            {"task": job.task, "bags": list(job.bags), "options": job.options, "seed": spec.seed}
        )
        bags = [str(b if Path(b).is_absolute() else base / b) for b in job.bags]
        args = {"bags": bags, "options": job.options}
        points.append(Point(len(points), h[:16], job.task, params, args, point_seed(h)))
    return points
