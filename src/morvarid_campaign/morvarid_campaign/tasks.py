"""What one point runs, in a worker (a pool process or a Ray task): never raises.

``run_point(point, out_dir)`` dispatches on the point's task and returns its record:
the point's id, index, task, parameters and seed, ``status`` ``ok`` or ``error`` (with
``error``: the exception type and message, ``traceback``: its last lines), the task's
metrics (flat scalars) and ``wall_s``. Tasks: ``closed_loop`` (a simulated scenario of
``morvarid_ekf.scenario``: per-line true cross-track RMSE and the worst and mean line,
the estimate's RMSE, the fixed-frame mean, the EKF's and raw fixes' position error),
``report`` (``morvarid report``'s per-line statistics of a bag), ``bathy``
(``morvarid bathy`` on bags into ``out_dir/jobs/<id>/``: its report.json's numbers) and
``identify`` (``morvarid identify``: the hull file's parameters and standard errors).
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import socket
import time
import traceback
from pathlib import Path
from typing import Any

NAN = float("nan")


def _num(x: Any) -> float:
    return NAN if x is None else float(x)


def _line_metrics(true_rmse, est_rmse) -> dict:
    """Per-line true RMSE, their worst and mean, the worst estimate RMSE (NaN lines left out)."""
    rmse = [_num(v) for v in true_rmse]
    finite = [v for v in rmse if math.isfinite(v)]
    est = [v for v in map(_num, est_rmse) if math.isfinite(v)]
    m = {f"rmse_line{k}": v for k, v in enumerate(rmse)}
    m["rmse_max"] = max(finite) if finite else NAN
    m["rmse_mean"] = sum(finite) / len(finite) if finite else NAN
    m["est_rmse_max"] = max(est) if est else NAN
    return m


def closed_loop(args: dict, _out: Path) -> dict:  # simulated: results.SIMULATED_TASKS
    from morvarid_ekf.scenario import Scenario, run_scenario

    r = run_scenario(Scenario(**args))
    m = _line_metrics(r["true_rmse"], r["est_rmse"])
    fm = [abs(v) for v in map(_num, r["fixed_mean"]) if math.isfinite(v)]
    m["fixed_mean_absmax"] = max(fm) if fm else NAN
    m["ekf_pos_rms"] = _num(r.get("ekf_pos"))
    m["raw_fix_rms"] = _num(r.get("raw_pos"))
    m["done_s"] = _num(r["done"])
    return m


def graph(args: dict, out: Path) -> dict:  # simulated: results.SIMULATED_TASKS
    """A sweep point through the full graph: ``morvarid launch sim`` with the point's law,
    current, misalignment and seed on its mission (on a leased ROS domain), then the
    report of its bag, with ``closed_loop``'s metric names (the graph always runs the EKF)."""
    import subprocess
    import sys

    from morvarid_common.domains import allocate_domain_id
    from morvarid_report.report import analyse, load_run

    out.mkdir(parents=True, exist_ok=True)
    mission = out / "mission.yaml"
    mission.write_text(args["mission"])
    run_dir, log_path = out / "run", out / "launch.log"
    exe = Path(sys.executable).with_name("morvarid")
    ce, cn = float(args.get("current_east", 0.0)), float(args.get("current_north", 0.0))
    lease = allocate_domain_id()
    try:
        cmd = [str(exe), "launch", "sim", "--mission", str(mission),
               "--guidance", str(args.get("algorithm", "alos")), "--current", f"{ce},{cn}",
               "--misalignment", str(float(args.get("misalignment_deg", 0.0))),
               "--seed", str(int(args["seed"]) % 2**31), "--speedup", str(args["speedup"]),
               "--domain-id", str(lease.domain_id), "--shore-port", "0", "--no-status",
               "--run-dir", str(run_dir)]  # fmt: skip
        with open(log_path, "w") as log:
            rc = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT, timeout=7200)
    finally:
        lease.close()
    if rc != 0:
        raise RuntimeError(f"morvarid launch sim exited {rc} (log {log_path})")
    rep = analyse(load_run(run_dir / "bag"))
    m = _line_metrics(
        [ln.truth.rmse if ln.truth is not None else None for ln in rep.lines],
        [ln.estimate.rmse for ln in rep.lines],
    )
    pos = [_num(ln.position_error.rms) for ln in rep.lines if ln.position_error]
    m["ekf_pos_rms"] = max(pos) if pos else NAN
    return m


def report(args: dict, _out: Path) -> dict:
    from morvarid_report.report import analyse, load_run

    opts = dict(args.get("options") or {})
    seg = {k: opts.pop(k) for k in ("min_line_length", "max_turn_deg") if k in opts}
    (bag,) = args["bags"]
    run = load_run(bag, **seg)
    rep = analyse(run, **opts)
    m: dict = {
        "simulated": bool(run.simulated),
        "source": run.source,
        "lines": float(len(rep.lines)),
    }
    for ln in rep.lines:
        m[f"rmse_line{ln.index}"] = _num(ln.estimate.rmse)
        if ln.truth is not None:
            m[f"true_rmse_line{ln.index}"] = _num(ln.truth.rmse)
    m["rmse_overall"] = _num(rep.overall.rmse)
    if rep.overall_truth is not None:
        m["true_rmse_overall"] = _num(rep.overall_truth.rmse)
    return m


def bathy(args: dict, out: Path) -> dict:
    import json

    from morvarid_report import bathy as cmd

    argv = [*args["bags"], "--out", str(out)]
    for k, v in sorted((args.get("options") or {}).items()):
        argv += [f"--{k.replace('_', '-')}", str(v)]
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = cmd.run(cmd.build_parser().parse_args(argv))
    if code != 0:
        why = " | ".join(ln for ln in err.getvalue().splitlines() if ln.strip())
        raise RuntimeError(f"morvarid bathy exited {code}: {why}")
    rep = json.loads((out / "report.json").read_text())
    m: dict = {k: float(v) for k, v in _flat(rep).items() if isinstance(v, int | float)}
    if isinstance(rep.get("simulated"), bool):
        m["simulated"] = rep["simulated"]
    return m


def identify(args: dict, out: Path) -> dict:
    """``morvarid identify`` on the job's bags, the hull file in ``out_dir/jobs/<id>/``:
    each parameter's value, standard error and whether it is identified."""
    import yaml

    from morvarid_ident import identify as cmd

    out.mkdir(parents=True, exist_ok=True)
    hull = out / "hull.yaml"
    argv = [*args["bags"], "--out", str(hull)]
    for k, v in sorted((args.get("options") or {}).items()):
        flag = f"--{k.replace('_', '-')}"
        argv += [flag] if v is True else [] if v is False else [flag, str(v)]
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = cmd.main(argv)
    if code != 0:
        why = " | ".join(ln for ln in err.getvalue().splitlines() if ln.strip())
        raise RuntimeError(f"morvarid identify exited {code}: {why}")
    doc = yaml.safe_load(hull.read_text())
    ident = doc["identification"]
    m: dict = {"simulated": doc["source"] == "simulated"}
    for name, p in ident["parameters"].items():
        m[f"{name}"] = float(p["value"])
        m[f"{name}.se"] = float(p["se"])
        m[f"{name}.identified"] = bool(p["identified"])
    m["misalignment_deg"] = float(doc["thrusters"]["misalignment_deg"])
    m["condition_number"] = float(ident["condition_number"])
    m["unidentified"] = float(len(ident["unidentified"]))
    return m


def _flat(d: dict, prefix: str = "", depth: int = 2) -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and depth > 0:
            out.update(_flat(v, key + ".", depth - 1))
        elif not isinstance(v, bool | dict | list):
            out[key] = v
    return out


TASKS = {
    "closed_loop": closed_loop,
    "graph": graph,
    "report": report,
    "bathy": bathy,
    "identify": identify,
}


def run_point(point: dict, out_dir: str) -> dict:
    """Run one point; its record (status ``error`` with the reason if it failed)."""
    rec = {
        "id": point["id"],
        "index": point["index"],
        "task": point["task"],
        **point["params"],
        "seed": point["seed"],
        "status": "ok",
        "error": "",
    }
    c0 = time.perf_counter()
    try:
        fn = TASKS.get(point["task"])
        if fn is None:
            raise ValueError(f"unknown task {point['task']!r}")
        out = Path(out_dir) / "jobs" / point["id"]
        if point["task"] != "closed_loop":
            out.mkdir(parents=True, exist_ok=True)
        rec.update(fn(dict(point["args"]), out))
    except BaseException as exc:  # noqa: BLE001 - a failing point is recorded, never fatal
        if isinstance(exc, KeyboardInterrupt):
            raise
        rec["status"] = "error"
        rec["error"] = f"{type(exc).__name__}: {exc}"
        rec["traceback"] = "".join(traceback.format_exception(exc)[-4:])
    rec["wall_s"] = time.perf_counter() - c0
    import morvarid_campaign

    rec["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    rec["code"] = str(Path(morvarid_campaign.__file__).parent)
    return rec
