"""Campaign specs: a YAML mapping naming a sweep or a batch of bag jobs, checked.

A sweep varies scenario parameters of ``morvarid_ekf.scenario.Scenario`` over a grid
(every combination of the listed values) or at random (``samples`` draws, each value
``{uniform: [lo, hi]}`` or ``{choice: [...]}``), ``replicates`` seeds per combination,
the other fields ``fixed``. A batch runs tasks (``report``, ``bathy``) over bags. The
format, with every key, is in docs/campaigns.md. ``load_spec`` raises ``SpecError``
with the reason when the spec is malformed; nothing is run from a refused spec.
"""

from __future__ import annotations

import copy
import dataclasses
import glob
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

KINDS = ("sweep", "batch")
MODES = ("grid", "random")
BATCH_TASKS = ("report", "bathy", "identify")
# what a task on a bag is not yet able to do, and why (the error a spec gets)
NOT_AVAILABLE: dict[str, str] = {}
# sweep parameters besides the Scenario fields: the current as speed and direction
CURRENT_POLAR = ("current_speed", "current_direction_deg")


class SpecError(ValueError):
    """A campaign spec that cannot be run; ``str(exc)`` says why."""


@dataclass(frozen=True)
class SweepSpec:
    mode: str
    parameters: dict[str, Any]  # name -> list (grid) or {uniform|choice} (random)
    fixed: dict[str, Any]
    replicates: int = 1
    samples: int = 0  # random: number of parameter draws
    graph_sample: int = 0  # points also run through the full graph (morvarid launch sim)
    graph_speedup: float = 4.0  # their --speedup


@dataclass(frozen=True)
class BatchJob:
    task: str
    bags: tuple[str, ...]
    options: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class PlotSpec:
    panel: str = "algorithm"
    x: str = "misalignment_deg"
    y: str = ""  # "" = the first varied current parameter
    metrics: tuple[str, ...] = ("rmse_mean", "rmse_max")


@dataclass(frozen=True)
class CampaignSpec:
    name: str
    kind: str
    seed: int
    sweep: SweepSpec | None = None
    jobs: tuple[BatchJob, ...] = ()
    plots: PlotSpec = PlotSpec()
    base_dir: str = "."  # the spec file's directory: relative bag paths start there

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def _scenario_fields() -> dict[str, Any]:
    from morvarid_ekf.scenario import Scenario

    return {f.name: f.default for f in dataclasses.fields(Scenario)}


def _check_value(name: str, v: Any, where: str) -> None:
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return
    if isinstance(v, int | float):
        if not math.isfinite(float(v)):
            raise SpecError(f"{where}: {name} must be finite, got {v!r}")
        return
    raise SpecError(f"{where}: {name} must be a number, string, bool or null, got {v!r}")


def _sweep(d: dict, known: dict) -> SweepSpec:
    if not isinstance(d, dict):
        raise SpecError("sweep must be a mapping")
    mode = d.get("mode", "grid")
    if mode not in MODES:
        raise SpecError(f"sweep.mode must be one of {MODES}, got {mode!r}")
    params = d.get("parameters")
    if not isinstance(params, dict) or not params:
        raise SpecError("sweep.parameters must be a non-empty mapping of name -> values")
    fixed = d.get("fixed") or {}
    if not isinstance(fixed, dict):
        raise SpecError("sweep.fixed must be a mapping")
    names = set(known) | set(CURRENT_POLAR)
    for where, group in (("sweep.parameters", params), ("sweep.fixed", fixed)):
        for k in group:
            if k == "seed":
                raise SpecError(f"{where}: 'seed' is derived per point from the campaign seed")
            if k not in names:
                raise SpecError(f"{where}: unknown parameter {k!r} (known: {sorted(names)})")
    both = set(params) & set(fixed)
    if both:
        raise SpecError(f"parameters both varied and fixed: {sorted(both)}")
    for k, v in params.items():
        if mode == "grid":
            if not isinstance(v, list) or not v:
                raise SpecError(f"sweep.parameters.{k}: a grid needs a non-empty list")
            for x in v:
                _check_value(k, x, "sweep.parameters")
        elif isinstance(v, list):
            if not v:
                raise SpecError(f"sweep.parameters.{k}: empty choice")
        elif not (isinstance(v, dict) and len(v) == 1 and set(v) <= {"uniform", "choice"}):
            raise SpecError(
                f"sweep.parameters.{k}: random needs {{uniform: [lo, hi]}} or {{choice: [...]}}"
            )
        elif "uniform" in v:
            u = v["uniform"]
            ok = isinstance(u, list) and len(u) == 2
            ok = ok and all(isinstance(x, int | float) and math.isfinite(x) for x in u)
            if not ok or u[0] > u[1]:
                raise SpecError(f"sweep.parameters.{k}.uniform must be [lo, hi], lo <= hi")
        elif not isinstance(v["choice"], list) or not v["choice"]:
            raise SpecError(f"sweep.parameters.{k}.choice must be a non-empty list")
    for k, v in fixed.items():
        _check_value(k, v, "sweep.fixed")
    if "algorithm" in params and mode == "grid":
        from morvarid_ekf.scenario import ALGORITHMS

        bad = [a for a in params["algorithm"] if a not in ALGORITHMS]
        if bad:
            raise SpecError(f"unknown guidance laws {bad} (known: {list(ALGORITHMS)})")
    replicates = d.get("replicates", 1)
    if not isinstance(replicates, int) or isinstance(replicates, bool) or replicates < 1:
        raise SpecError(f"sweep.replicates must be an integer >= 1, got {replicates!r}")
    samples = d.get("samples", 0)
    if mode == "random" and (not isinstance(samples, int) or samples < 1):
        raise SpecError("sweep.samples must be an integer >= 1 for a random sweep")
    graph = d.get("graph_sample", 0)
    if not isinstance(graph, int) or graph < 0:
        raise SpecError(f"sweep.graph_sample must be an integer >= 0, got {graph!r}")
    speedup = d.get("graph_speedup", 4.0)
    if not isinstance(speedup, int | float) or isinstance(speedup, bool) or speedup < 0:
        raise SpecError(f"sweep.graph_speedup must be a number >= 0, got {speedup!r}")
    if graph and ("mission" in params or fixed.get("mission", "") is None):
        raise SpecError(
            "sweep.graph_sample needs one mission file for every point (the graph's planner "
            "plans from its corners; a boustrophedon 'mission: null' has none)"
        )
    return SweepSpec(
        mode, copy.deepcopy(params), copy.deepcopy(fixed), replicates, samples, graph,
        float(speedup),
    )  # fmt: skip


def _batch(d: Any, base: Path) -> tuple[BatchJob, ...]:
    if not isinstance(d, dict):
        raise SpecError("batch must be a mapping with 'jobs' or 'bags' + 'tasks'")
    raw = list(d.get("jobs") or [])
    if "bags" in d or "tasks" in d:
        bags, tasks = d.get("bags"), d.get("tasks")
        if not isinstance(bags, list) or not isinstance(tasks, list) or not bags or not tasks:
            raise SpecError("batch.bags and batch.tasks must be non-empty lists")
        found = []
        for pattern in bags:
            hits = (
                sorted(glob.glob(str(base / pattern))) if any(c in pattern for c in "*?[") else []
            )
            found += [
                str(Path(h).relative_to(base)) if h.startswith(str(base)) else h for h in hits
            ] or [pattern]
        raw += [
            {"task": t, "bag": b, "options": d.get("options") or {}} for b in found for t in tasks
        ]
    if not raw:
        raise SpecError("batch has no jobs")
    jobs = []
    for i, j in enumerate(raw):
        if not isinstance(j, dict) or "task" not in j:
            raise SpecError(f"batch job {i}: a mapping with 'task' and 'bag' (or 'bags')")
        task = j["task"]
        if task not in BATCH_TASKS:
            raise SpecError(f"batch job {i}: unknown task {task!r} (known: {list(BATCH_TASKS)})")
        if task in NOT_AVAILABLE:
            raise SpecError(f"batch job {i}: {NOT_AVAILABLE[task]}")
        bags = j.get("bags", [j["bag"]] if "bag" in j else None)
        if not isinstance(bags, list) or not bags or not all(isinstance(b, str) for b in bags):
            raise SpecError(f"batch job {i}: 'bag' must be a path or 'bags' a list of paths")
        opts = j.get("options") or {}
        if not isinstance(opts, dict):
            raise SpecError(f"batch job {i}: options must be a mapping")
        jobs.append(BatchJob(task, tuple(bags), dict(opts)))
    return tuple(jobs)


def spec_from_dict(d: Any, base_dir: str | Path = ".") -> CampaignSpec:
    """Check and build a spec from its parsed YAML (``SpecError`` when malformed)."""
    if isinstance(d, dict) and set(d) == {"campaign"}:
        d = d["campaign"]
    if not isinstance(d, dict):
        raise SpecError("a campaign spec is a mapping (optionally under 'campaign:')")
    allowed = {"name", "kind", "seed", "sweep", "batch", "plots"}
    extra = set(d) - allowed
    if extra:
        raise SpecError(f"unknown keys {sorted(extra)} (known: {sorted(allowed)})")
    kind = d.get("kind", "sweep" if "sweep" in d else "batch")
    if kind not in KINDS:
        raise SpecError(f"kind must be one of {KINDS}, got {kind!r}")
    seed = d.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise SpecError(f"seed must be an integer >= 0, got {seed!r}")
    name = str(d.get("name", "campaign"))
    base = Path(base_dir).resolve()
    plots = d.get("plots") or {}
    if not isinstance(plots, dict) or set(plots) - {"panel", "x", "y", "metrics"}:
        raise SpecError("plots takes panel, x, y and metrics")
    if "metrics" in plots:
        plots["metrics"] = tuple(plots["metrics"])
    pspec = PlotSpec(**plots)
    if kind == "sweep":
        if "sweep" not in d:
            raise SpecError("a sweep spec needs a 'sweep' mapping")
        sw = _sweep(d["sweep"], _scenario_fields())
        return CampaignSpec(name, kind, seed, sweep=sw, plots=pspec, base_dir=str(base))
    if "batch" not in d:
        raise SpecError("a batch spec needs a 'batch' mapping")
    return CampaignSpec(
        name, kind, seed, jobs=_batch(d["batch"], base), plots=pspec, base_dir=str(base)
    )


def load_spec(path: str | Path) -> CampaignSpec:
    """Read and check a campaign spec file."""
    p = Path(path)
    try:
        d = yaml.safe_load(p.read_text())
    except OSError as exc:
        raise SpecError(f"cannot read {p}: {exc}") from exc
    except yaml.YAMLError as exc:
        raise SpecError(f"{p} is not valid YAML: {exc}") from exc
    return spec_from_dict(d, p.parent)
