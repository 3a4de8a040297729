"""``morvarid campaign SPEC.yaml --out DIR [--workers N] [--ray auto|ADDRESS]``.

Loads and checks the spec, expands its points, runs those not yet in ``DIR`` (local
process pool, or Ray), then writes ``DIR/results.parquet``, ``results.csv``,
``plots/heatmap_*.png``, ``summary.md``/``summary.json`` and ``spec.json`` (the checked
spec). Exit 0 when every point ran (failed points are in the table, with their
errors, and counted), 2 for a refused spec, 1 when points are still missing
(``--limit``). A sweep is labelled simulated everywhere it is written.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from .points import expand
from .results import build_table, summarise, write_tables
from .runner import run_points
from .spec import CampaignSpec, SpecError, load_spec


def run_campaign(
    spec: CampaignSpec,
    out: str | Path,
    *,
    workers: int = 2,
    ray_address: str | None = None,
    retry_failed: bool = False,
    progress: bool = True,
    limit: int | None = None,
) -> dict:
    """Run ``spec`` into ``out`` (resuming what is there); the summary dict, with
    ``complete`` False when ``limit`` left points to run."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    points = expand(spec)
    (out / "spec.json").write_text(
        json.dumps(spec.to_dict(), indent=2, sort_keys=True, default=list)
    )
    c0 = time.perf_counter()
    ran: list[str] = []
    records = run_points(
        points,
        out,
        workers=workers,
        ray_address=ray_address,
        retry_failed=retry_failed,
        progress=progress,
        limit=limit,
        on_record=lambda r: ran.append(r["id"]),
    )
    wall = time.perf_counter() - c0
    table = build_table(points, records)
    files = write_tables(table, out)
    label = "simulated" if spec.kind == "sweep" else "from the bags (see each bag's source)"
    summary = summarise(spec, table, out, wall, label, len(ran))
    summary["files"] = files
    summary["complete"] = table.num_rows == len(points)
    summary["backend"] = f"ray {ray_address}" if ray_address else f"local pool, {workers} workers"
    return summary


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="morvarid campaign", description=__doc__.splitlines()[0])
    ap.add_argument("spec", help="campaign spec (YAML; docs/campaigns.md)")
    ap.add_argument("--out", required=True, help="output directory (rerun: resumes)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                    help="local processes (0: in this process); with --ray auto, the local Ray's CPUs")  # fmt: skip
    ap.add_argument("--ray", metavar="auto|ADDRESS", default=None,
                    help="run on Ray: auto = the local cluster or a new local Ray; else a cluster address")  # fmt: skip
    ap.add_argument("--retry-failed", action="store_true", help="run failed points again")
    ap.add_argument("--limit", type=int, default=None, help="run at most N points, then stop")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    if args.workers < 0 or (args.limit is not None and args.limit < 0):
        print("error: --workers and --limit must be >= 0", file=sys.stderr)
        return 2
    try:
        spec = load_spec(args.spec)
        summary = run_campaign(
            spec,
            args.out,
            workers=args.workers,
            ray_address=args.ray,
            retry_failed=args.retry_failed,
            progress=not args.no_progress,
            limit=args.limit,
        )
    except SpecError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(
        f"{summary['name']} ({summary['label']}): {summary['points']} points in the table, "
        f"{summary['ok']} ok, {summary['failed']} failed; {summary['ran']} run now in "
        f"{summary['wall_s']:.1f} s ({summary['backend']}), the others stored before; "
        f"{args.out}/results.parquet, results.csv, summary.md"
    )
    for f in summary["failures"][:5]:
        print(f"  failed {f['id']}: {f['error']}", file=sys.stderr)
    return 0 if summary["complete"] else 1
