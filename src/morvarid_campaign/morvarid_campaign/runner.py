"""Run a campaign's points on a local process pool or on Ray, resumably.

Each finished point's record is appended to ``OUT/points.jsonl`` (one JSON line,
flushed and fsync'ed) as it finishes, so an interrupted campaign loses only the points
in flight; a rerun reads the file (a torn last line is ignored), skips the points
already there (their ids: ``points.expand``) and runs the rest. ``--retry-failed``
runs the failed ones again. Local: ``concurrent.futures.ProcessPoolExecutor`` (fork);
a worker that dies takes only its point (recorded as an error) and a fresh pool runs
the rest. Ray: ``ray.init(address=..., runtime_env={"py_modules": [...]})`` ships the
workspace packages the tasks import, so the nodes of a cluster need only the locked
third-party requirements, not this checkout; each point is one Ray task (1 CPU).
"""

from __future__ import annotations

import json
import logging
import multiprocessing as mp
import os
import sys
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from .points import Point
from .tasks import run_point

RECORDS = "points.jsonl"
# the workspace packages a task imports (shipped to Ray as py_modules)
SHIPPED = (
    "morvarid_campaign",
    "morvarid_common",
    "morvarid_model",
    "morvarid_guidance",
    "morvarid_ekf",
    "morvarid_bag",
    "morvarid_bathy",
    "morvarid_drivers",
    "morvarid_report",
)


def read_records(out: Path) -> dict[str, dict]:
    """The stored records by point id (a torn last line, from a kill, is left out)."""
    path = out / RECORDS
    recs: dict[str, dict] = {}
    if not path.exists():
        return recs
    with path.open() as f:
        for line in f:
            try:
                r = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(r, dict) and "id" in r:
                recs[r["id"]] = r
    return recs


class RecordStore:
    """Append-only JSON lines of finished points."""

    def __init__(self, out: Path):
        out.mkdir(parents=True, exist_ok=True)
        self.path = out / RECORDS
        torn = self.path.exists() and self.path.stat().st_size > 0
        if torn:
            with self.path.open("rb") as f:
                f.seek(-1, os.SEEK_END)
                torn = f.read(1) != b"\n"
        self._f = self.path.open("a")
        if torn:  # a kill mid-write: end that line so the next record starts its own
            self._f.write("\n")

    def add(self, rec: dict) -> None:
        self._f.write(json.dumps(rec, sort_keys=True) + "\n")
        self._f.flush()
        os.fsync(self._f.fileno())

    def close(self) -> None:
        self._f.close()


class Progress:
    """A one-line progress bar on stderr (no dependency): done/total, failed, rate, ETA."""

    def __init__(self, total: int, done: int = 0, enabled: bool = True, stream=None):
        self.total, self.done, self.failed = total, done, 0
        self.start_done = done
        self.t0 = time.monotonic()
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self._last = 0.0

    def update(self, rec: dict) -> None:
        self.done += 1
        self.failed += rec.get("status") != "ok"
        now = time.monotonic()
        if self.enabled and (now - self._last > 0.2 or self.done == self.total):
            self._last = now
            n = self.done - self.start_done
            rate = n / max(now - self.t0, 1e-9)
            eta = (self.total - self.done) / rate if rate > 0 else float("inf")
            w = 30
            fill = int(w * self.done / max(self.total, 1))
            self.stream.write(
                f"\r[{'#' * fill}{'.' * (w - fill)}] {self.done}/{self.total} "
                f"failed {self.failed}  {rate:.2f} pts/s  ETA {eta:5.0f} s "
            )
            if self.done == self.total:
                self.stream.write("\n")
            self.stream.flush()


def run_local(points: list[Point], out: Path, workers: int) -> Iterator[dict]:
    """Records as points finish: ``workers`` fork processes (0: in this process), one
    point in flight per worker. If a worker dies, the points in flight then are rerun
    one by one, each alone in a fresh process, so the crash is charged to its own point."""
    todo = deque(p.to_dict() for p in points)
    if workers <= 0:
        for p in todo:
            yield run_point(p, str(out))
        return
    ctx = mp.get_context("fork")
    while todo:
        suspects: list[dict] = []
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            running: dict = {}
            while (todo or running) and not suspects:
                while todo and len(running) < workers:
                    try:
                        f = pool.submit(run_point, todo[0], str(out))
                    except BrokenProcessPool:  # a worker died since the last wait
                        break
                    running[f] = todo.popleft()
                if not running:  # broken with nothing in flight: a fresh pool
                    break
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                for f in finished:
                    p = running.pop(f)
                    try:
                        rec = f.result()
                    except BrokenProcessPool:
                        suspects.append(p)
                        continue
                    yield rec
            suspects += list(running.values())
        for p in suspects:
            yield _alone(p, out, ctx)


def _alone(p: dict, out: Path, ctx) -> dict:
    with ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
        try:
            return pool.submit(run_point, p, str(out)).result()
        except BrokenProcessPool as exc:
            return _crashed(p, exc)


def _crashed(p: dict, exc: BaseException) -> dict:
    return {
        "id": p["id"],
        "index": p["index"],
        "task": p["task"],
        **p["params"],
        "seed": p["seed"],
        "status": "error",
        "error": f"worker process died: {type(exc).__name__}: {exc}",
        "wall_s": float("nan"),
    }


def runtime_env(extra: dict | None = None) -> dict:
    """The Ray runtime environment shipping the task code (``py_modules``)."""
    import importlib

    mods = [str(Path(importlib.import_module(m).__file__).parent) for m in SHIPPED]
    env = {"py_modules": mods, "excludes": ["__pycache__", "*.pyc", "*.nbi", "*.nbc"]}
    env.update(extra or {})
    return env


def run_ray(
    points: list[Point], out: Path, address: str, num_cpus: int | None = None
) -> Iterator[dict]:
    """Records as points finish, one Ray task each; ``address`` ``auto`` (the local
    cluster ``ray start`` made, else a new local Ray of ``num_cpus``) or a cluster's
    address. A Ray the caller initialised is used as it is (and left running): Ray
    uploads local code only at ``ray.init``, so such a caller passes ``runtime_env()``."""
    import ray

    ours = not ray.is_initialized()
    if ours:
        kw = {
            "runtime_env": runtime_env(),
            "log_to_driver": False,
            "logging_level": logging.WARNING,
        }
        if address != "auto":
            ray.init(address=address, **kw)
        else:
            try:  # a new local Ray of num_cpus, unless one `ray start` made is found
                ray.init(num_cpus=num_cpus, include_dashboard=False, **kw)
            except ValueError:  # joining an existing cluster: its own CPUs and settings
                ray.init(**kw)
    try:
        task = ray.remote(num_cpus=1, max_retries=0)(run_point)
        refs = {task.remote(p.to_dict(), str(out)): p for p in points}
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for r in ready:
                try:
                    yield ray.get(r)
                except Exception as exc:  # noqa: BLE001 - a dead worker/node: that point fails
                    yield _crashed(refs[r].to_dict(), exc)
    finally:
        if ours:
            ray.shutdown()


def run_points(
    points: list[Point],
    out: Path,
    *,
    workers: int = 2,
    ray_address: str | None = None,
    retry_failed: bool = False,
    progress: bool = True,
    limit: int | None = None,
    on_record: Callable[[dict], None] | None = None,
) -> dict[str, dict]:
    """Run the points not yet stored in ``out`` (at most ``limit`` of them: a campaign
    stopped part way), storing each record as it finishes; all stored records by id."""
    done = read_records(out)
    if retry_failed:
        done = {k: v for k, v in done.items() if v.get("status") == "ok"}
    todo = [p for p in points if p.id not in done]
    if limit is not None:
        todo = todo[:limit]
    bar = Progress(len(points), sum(p.id in done for p in points), progress)
    store = RecordStore(out)
    try:
        it: Iterable[dict] = (
            run_ray(todo, out, ray_address, workers or None)
            if ray_address
            else run_local(todo, out, workers)
        )
        for rec in it:
            store.add(rec)
            done[rec["id"]] = rec
            bar.update(rec)
            if on_record is not None:
                on_record(rec)
    finally:
        store.close()
    return done
