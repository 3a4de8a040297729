"""System identification from bags recorded through the real node graph (issue 18).

SIMULATED water, the real graph: ``morvarid launch sim`` with the simulated hull set to
a hull file 10-30 % off the defaults (``morvarid_ident.scenarios.TRUE_DIAGONAL``, via
``--set sim_hull.hull=FILE``; the EKF keeps the default hull, as a crew's would before
it has measured its own), a 5 N / 3 N m sea, and a mission whose ``excitation:`` is
``zigzag`` or ``circles`` (the planner's identification manoeuvres), recorded by the
recorder node. Then ``morvarid identify`` of the bags with the EKF's states
(``--source odometry``: the estimate, smoothed 2 s; and with ``--free-start``) and
separately the truth topic (``--source truth``); every parameter compared with the true
hull file; ``morvarid resim`` of each bag with each hull. ``--bags`` identifies bags
of an earlier run again. Two graph runs
(one per excitation), each ending when the guidance finishes.

    .venv/bin/python bench/bench_ident_graph.py [--speedup 2] [--domain-id N] [--keep]
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml
from bench_graph import MORVARID, Launch, _load
from morvarid_common.testing import allocate_domain_id
from morvarid_model.params import MORVARID as DEFAULT
from morvarid_model.params import hull_to_dict

from morvarid_ident import scenarios as sc

AREA = [[0.0, 0.0], [120.0, 0.0], [120.0, 50.0], [0.0, 50.0]]  # ENU m, the sim's map
# (label, --source, options): the EKF's states as they are, the same with each segment's
# start estimated (u, v weighed less: they carry the EKF's default hull), the truth
FITS = (("odometry", "odometry", ()), ("odometry_free_start", "odometry", ("--free-start",)),
        ("truth", "truth", ()))  # fmt: skip
HULL_TERMS = ("m11", "m22", "m33", "du", "du2", "du3", "dv", "dv2", "dv3", "dr", "dr2", "dr3")


def write_inputs(d: Path) -> tuple[Path, dict[str, Path]]:
    """The true hull file and one mission per excitation (all simulated)."""
    hull = d / "true_hull.yaml"
    hull.write_text("# SIMULATED true hull (morvarid_ident.scenarios.TRUE_DIAGONAL)\n"
                    + yaml.safe_dump({"hull": hull_to_dict(sc.TRUE_DIAGONAL)}, sort_keys=False))  # fmt: skip
    missions = {}
    for kind in ("zigzag", "circles"):
        m = {"mission": {"name": f"ident_{kind}", "frame": "enu", "corners": AREA,
                         "line_spacing": 10.0, "speed": 1.1, "excitation": kind}}  # fmt: skip
        missions[kind] = d / f"{kind}.yaml"
        missions[kind].write_text(yaml.safe_dump(m, sort_keys=False))
    return hull, missions


def run_graph(kind: str, mission: Path, hull: Path, d: Path, speedup: float, domain) -> Path:
    """One ``morvarid launch sim`` of the mission until the guidance finishes; its bag."""
    lease = allocate_domain_id() if domain is None else None
    dom = lease.domain_id if lease else int(domain)
    run_dir = d / f"run_{kind}"
    cap = 60.0 + 600.0 / speedup
    args = ["--mission", str(mission), "--speedup", str(speedup), "--duration", f"{cap:.0f}",
            "--set", f"sim_hull.hull={hull}", "--set", "sim_hull.wave_force=5.0",
            "--set", "sim_hull.wave_moment=3.0", "--set", "sim_hull.env_seed=3"]  # fmt: skip
    launch = Launch("sim", dom, run_dir, args)
    t0 = time.monotonic()
    try:
        code = launch.wait(cap + 90.0)
    finally:
        launch.stop()
        if lease:
            lease.close()
    res = run_dir / "launch_result.txt"
    result = res.read_text().strip() if res.exists() else launch.text()[-400:]
    print(f"  {kind}: exit {code}, {time.monotonic() - t0:.0f} s wall: {result}")
    return run_dir / "bag"


def identify(bags: list[Path], source: str, out: Path, extra=()) -> dict:
    cmd = [MORVARID, "identify", *map(str, bags), "--source", source, "--out", str(out), "--json"]
    cmd += list(extra)
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    if p.returncode:
        raise RuntimeError(f"morvarid identify failed: {p.stderr[-1000:]}")
    return json.loads(p.stdout)


def resim(bag: Path, hull: Path | None) -> dict:
    cmd = [MORVARID, "resim", str(bag), "--source", "truth", "--json"]
    cmd += ["--hull", str(hull)] if hull else []
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    return json.loads(p.stdout)["divergence"] if p.returncode == 0 else {}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speedup", type=float, default=2.0)
    ap.add_argument("--domain-id", type=int, default=None, help="default: a leased one")
    ap.add_argument("--keep", action="store_true", help="keep the run directories")
    ap.add_argument("--bags", nargs="*", default=None, help="identify these bags, no runs")
    a = ap.parse_args()
    d = Path(tempfile.mkdtemp(prefix="bench_ident_graph_"))
    print(f"bench_ident_graph: {_load()}; {d}")
    hull, missions = write_inputs(d)
    if a.bags:
        bags = [Path(b) for b in a.bags]
    else:
        bags = [run_graph(k, m, hull, d, a.speedup, a.domain_id) for k, m in missions.items()]
    fits = {}
    for key, source, extra in FITS:
        t0 = time.perf_counter()
        fits[key] = identify(bags, source, d / f"hull_{key}.yaml", extra)
        print(f"identify --source {source} {' '.join(extra)}: {time.perf_counter() - t0:.0f} s")
    print(f"\n{'param':8s} {'true':>9s} {'default':>9s} | "
          + " | ".join(f"{k:>24s}" for k, _, _ in FITS))  # fmt: skip
    print(
        f"{'':8s} {'':9s} {'':9s} | "
        + " | ".join(f"{'estimate':>9s} {'err %':>7s} {'id':>3s} {'z':>4s}" for _ in FITS)
    )
    for n in HULL_TERMS:
        tv, dv = getattr(sc.TRUE_DIAGONAL, n), getattr(DEFAULT, n)
        row = f"{n:8s} {tv:9.4g} {dv:9.4g}"
        for key, _, _ in FITS:
            p = fits[key]["identification"]["parameters"][n]
            err = 100 * (p["value"] - tv) / tv
            z = (p["value"] - tv) / p["se"] if p["se"] > 0 else float("inf")
            row += f" | {p['value']:9.4g} {err:7.2f} {'yes' if p['identified'] else 'no':>3s}"
            row += f" {z:4.1f}"
        print(row)
    for key, _, _ in FITS:
        f = fits[key]
        print(f"{key}: misalignment {f['thrusters']['misalignment_deg']:+.3f} deg (true 0), "
              f"gains {f['thrusters']['gain_port']:.4f} / {f['thrusters']['gain_stbd']:.4f} "
              f"(true 1); not identified: {', '.join(f['identification']['unidentified'])}")  # fmt: skip
    print("\nresim of each bag (truth topic), position off the recorded track:")
    for bag in bags:
        hulls = [("default", None)] + [(k, d / f"hull_{k}.yaml") for k, _, _ in FITS]
        for label, h in [*hulls, ("true", hull)]:
            div = resim(bag, h)
            print(
                f"  {bag.parent.name:12s} {label:20s} "
                + "  ".join(f"{t:>5s} s {v['position_m']:6.2f} m" for t, v in div.items())
            )
    if a.keep or a.bags:
        print(f"kept {d}")
    else:
        shutil.rmtree(d, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
