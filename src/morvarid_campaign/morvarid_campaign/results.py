"""A campaign's results: one table (Parquet and CSV), heat maps and a summary.

The table has one row per point, in the points' order: id, simulated, index, task, the varied
parameters (and replicate, or the bag), seed, status, error, the task's metrics, and
``wall_s`` (the only column that differs between two runs of the same spec: timing).
Heat maps (matplotlib): a metric (default the mean and the worst line's true cross-track
RMSE) over the x and y parameters (misalignment, current), one panel per law, the cell
the mean over the other parameters and the replicates (a random sweep's values binned).
``summary.md``/``summary.json``: counts, failures and their errors, and the sensitivity
table (per law: the metric's mean per y row and x column).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from .points import Point
from .spec import CampaignSpec

HEAD = ("id", "index", "task")
SIMULATED_TASKS = ("closed_loop", "graph")
TAIL = ("seed", "status", "error")
TIMING_COLUMNS = ("wall_s",)
NOT_TABLE = ("traceback", "worker", "code")  # kept in points.jsonl only
LABELS = ("simulated", "source")  # the data's label and source, not metrics
CURRENTS = ("current_north", "current_east", "current_speed")
BINS = 5


def _natural(s: str):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", s)]


def _column(values: list) -> pa.Array:
    present = [v for v in values if v is not None]
    if present and all(isinstance(v, bool) for v in present):
        return pa.array(values, pa.bool_())
    if present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return pa.array(values, pa.int64())
    if present and all(isinstance(v, int | float) and not isinstance(v, bool) for v in present):
        return pa.array([float("nan") if v is None else float(v) for v in values], pa.float64())
    return pa.array(["" if v is None else str(v) for v in values], pa.string())


def build_table(points: list[Point], records: dict[str, dict]) -> pa.Table:
    """The campaign table of ``points`` (only those with a record), in point order."""
    rows = [records[p.id] for p in points if p.id in records]
    params = list(dict.fromkeys(k for p in points for k in p.params))
    fixed = set(HEAD) | set(TAIL) | set(params) | set(NOT_TABLE) | set(TIMING_COLUMNS)
    fixed |= set(LABELS)
    metrics = sorted({k for r in rows for k in r if k not in fixed}, key=_natural)
    source = ["source"] if any("source" in r for r in rows) else []
    cols = [*HEAD, *source, *params, *TAIL, *metrics, *TIMING_COLUMNS]
    table = {c: _column([r.get(c) for r in rows]) for c in cols}
    # the label beside every row: a sweep's points are simulated; a bag's is its own
    # (None when a failed job never read it)
    sim = [True if r.get("task") in SIMULATED_TASKS else r.get("simulated") for r in rows]
    table = {"id": table.pop("id"), "simulated": pa.array(sim, pa.bool_()), **table}
    label = "simulated" if sim and all(sim) else "see the simulated column"
    return pa.table(table, metadata={"morvarid.label": label})


def table_digest(table: pa.Table) -> str:
    """SHA-256 of the table without its timing columns, as CSV (NaN equal to NaN): the
    same spec gives the same digest on the pool, in one process and on Ray."""
    import hashlib
    import io

    keep = [c for c in table.column_names if c not in TIMING_COLUMNS]
    buf = io.BytesIO()
    pacsv.write_csv(table.select(keep), buf)
    return hashlib.sha256(buf.getvalue()).hexdigest()


def write_tables(table: pa.Table, out: Path) -> dict[str, str]:
    pq.write_table(table, out / "results.parquet")
    pacsv.write_csv(table, out / "results.csv")
    return {"parquet": "results.parquet", "csv": "results.csv"}


def _axis(values: np.ndarray, random: bool) -> tuple[np.ndarray, list[float]]:
    """Cell index of each value and the axis labels (a random sweep's: bin centres)."""
    if not random:
        levels = sorted(set(values.tolist()))
        return np.array([levels.index(v) for v in values]), levels
    lo, hi = float(values.min()), float(values.max())
    edges = np.linspace(lo, hi if hi > lo else lo + 1.0, BINS + 1)
    idx = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, BINS - 1)
    return idx, [0.5 * (a + b) for a, b in zip(edges[:-1], edges[1:], strict=True)]


def sensitivity(table: pa.Table, spec: CampaignSpec, metric: str) -> dict | None:
    """Per panel (law): the mean of ``metric`` per (y, x) cell over everything else."""
    d = table.to_pydict()
    y = spec.plots.y or next((c for c in CURRENTS if c in d), "")
    x, panel = spec.plots.x, spec.plots.panel
    if not (x in d and y in d and metric in d and d[metric]):
        return None
    ok = np.array([s == "ok" for s in d["status"]])
    random = spec.sweep is not None and spec.sweep.mode == "random"
    xi, xs = _axis(np.asarray(d[x], float), random)
    yi, ys = _axis(np.asarray(d[y], float), random)
    vals = np.asarray(d[metric], float)
    panels = list(dict.fromkeys(d[panel])) if panel in d else [""]
    out = {"x": x, "y": y, "metric": metric, "xs": xs, "ys": ys, "panels": {}}
    for name in panels:
        sel = ok & (np.array(d[panel]) == name if panel in d else True)
        grid = np.full((len(ys), len(xs)), np.nan)
        count = np.zeros_like(grid, dtype=int)
        for i in range(len(ys)):
            for j in range(len(xs)):
                m = sel & (yi == i) & (xi == j) & np.isfinite(vals)
                if m.any():
                    grid[i, j] = float(vals[m].mean())
                    count[i, j] = int(m.sum())
        out["panels"][str(name)] = {"mean": grid.tolist(), "n": count.tolist()}
    return out


def heat_maps(sens: dict, path: Path, title: str) -> Path:
    """One heat map per panel (law) of a ``sensitivity`` result, annotated."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(sens["panels"])
    grids = [np.array(sens["panels"][n]["mean"], float) for n in names]
    finite = np.concatenate([g[np.isfinite(g)] for g in grids]) if grids else np.array([])
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    fig, axes = plt.subplots(
        1, len(names), figsize=(3.2 * len(names) + 1.0, 3.4), squeeze=False, layout="constrained"
    )
    im = None
    for ax, name, g in zip(axes[0], names, grids, strict=True):
        im = ax.imshow(g, origin="lower", cmap="viridis", vmin=vmin, vmax=vmax, aspect="auto")
        ax.set_xticks(range(len(sens["xs"])), [f"{v:g}" for v in sens["xs"]])
        ax.set_yticks(range(len(sens["ys"])), [f"{v:.2g}" for v in sens["ys"]])
        ax.set_xlabel(sens["x"])
        ax.set_title(name or sens["metric"])
        for (i, j), v in np.ndenumerate(g):
            if math.isfinite(v):
                ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=7, color="w")
    axes[0][0].set_ylabel(sens["y"])
    fig.colorbar(im, ax=axes[0].tolist(), label=f"{sens['metric']} (m)")
    fig.suptitle(title, fontsize=9)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def markdown_table(sens: dict) -> str:
    """The sensitivity table as Markdown: one row per (law, y), one column per x."""
    head = f"| law | {sens['y']} | " + " | ".join(f"{sens['x']} {v:g}" for v in sens["xs"]) + " |"
    rule = "|---|---|" + "---|" * len(sens["xs"])
    rows = [head, rule]
    for name, p in sens["panels"].items():
        for i, yv in enumerate(sens["ys"]):
            cells = " | ".join("-" if not math.isfinite(v) else f"{v:.3f}" for v in p["mean"][i])
            rows.append(f"| {name} | {yv:.3g} | {cells} |")
    return "\n".join(rows)


def marginal_table(sens: dict) -> str:
    """Per law: the metric's mean per y value (over x) and per x value (over y), from
    the cells (each cell the same number of points in a grid)."""
    ys = " | ".join(f"{sens['y']} {v:.3g}" for v in sens["ys"])
    xs = " | ".join(f"{sens['x']} {v:g}" for v in sens["xs"])
    rows = [f"| law | {ys} | {xs} |", "|---|" + "---|" * (len(sens["ys"]) + len(sens["xs"]))]
    for name, p in sens["panels"].items():
        g = np.array(p["mean"], float)
        by_y = [np.nanmean(r) if np.isfinite(r).any() else np.nan for r in g]
        by_x = [np.nanmean(c) if np.isfinite(c).any() else np.nan for c in g.T]
        cells = " | ".join("-" if not math.isfinite(v) else f"{v:.2f}" for v in [*by_y, *by_x])
        rows.append(f"| {name} | {cells} |")
    return "\n".join(rows)


def summarise(
    spec: CampaignSpec, table: pa.Table, out: Path, wall: float, label: str, ran: int = 0
) -> dict:
    """Write plots, summary.md and summary.json; the summary as a dict."""
    d = table.to_pydict()
    n = table.num_rows
    failed = [(i, e) for i, s, e in zip(d["id"], d["status"], d["error"], strict=True) if s != "ok"]
    summary = {
        "name": spec.name,
        "kind": spec.kind,
        "label": label,
        "points": n,
        "ok": n - len(failed),
        "failed": len(failed),
        "failures": [{"id": i, "error": e} for i, e in failed[:50]],
        "wall_s": wall,
        "ran": ran,
        "table_sha256": table_digest(table),
        "point_wall_s_sum": float(np.nansum(d.get("wall_s", [0.0]))),
        "sensitivity": {},
        "plots": [],
    }
    lines = [f"# Campaign {spec.name} ({label})", ""]
    lines.append(
        f"{n} points, {n - len(failed)} ok, {len(failed)} failed; this invocation ran {ran} "
        f"in {wall:.1f} s wall (the others were stored by an earlier one); the points' own "
        f"run times add up to {summary['point_wall_s_sum']:.0f} s"
    )
    lines.append(f"table SHA-256 (without wall_s): `{summary['table_sha256']}`")
    if spec.kind == "sweep":
        (out / "plots").mkdir(exist_ok=True)
        for metric in spec.plots.metrics:
            sens = sensitivity(table, spec, metric)
            if sens is None:
                continue
            summary["sensitivity"][metric] = sens
            png = heat_maps(
                sens, out / "plots" / f"heatmap_{metric}.png", f"{spec.name}: {metric} ({label})"
            )
            summary["plots"].append(str(png.relative_to(out)))
            lines += [
                "",
                f"## {metric} (m), mean over replicates ({label})",
                "",
                markdown_table(sens),
                "",
                f"Marginal means of {metric} (m; {label}):",
                "",
                marginal_table(sens),
            ]
    if failed:
        lines += ["", "## Failures", ""] + [f"- `{i}`: {e}" for i, e in failed[:50]]
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    (out / "summary.json").write_text(json.dumps(summary, indent=2, sort_keys=True, default=float))
    return summary
