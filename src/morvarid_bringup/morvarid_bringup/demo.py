"""``morvarid demo``: the main job. A full simulated survey through the real node graph,
recorded and reported.

Design notes: ``docs/design/bringup.md``, section ``morvarid_bringup.demo``.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from pathlib import Path


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="morvarid demo", description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--run-dir",
        type=Path,
        default=None,
        help="run directory (default runs/demo-<date>-<time>); must not exist",
    )
    p.add_argument("--speedup", type=float, default=3.0, help="sim time per wall second (3)")
    p.add_argument("--guidance", default="alos", choices=["search_ball", "los", "ilos", "alos"])
    p.add_argument("--current", default=None, help="simulated current E,N in m/s")
    p.add_argument("--misalignment", default=None, help="simulated thruster misalignment, deg")
    p.add_argument("--seed", default=None, help="seed of the simulated noise")
    p.add_argument("--mission", default=None, help="mission YAML (default: the Caspian field)")
    p.add_argument("--domain-id", type=int, default=None)
    p.add_argument(
        "--timeout",
        type=float,
        default=1800.0,
        help="wall-clock seconds before the run is called failed (1800)",
    )
    p.add_argument("--no-plots", action="store_true")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from morvarid_report import report

    from . import cli

    run_dir = args.run_dir or Path("runs") / time.strftime("demo-%Y%m%d-%H%M%S")
    if run_dir.exists():
        print(f"morvarid demo: {run_dir} exists; give a new --run-dir", file=sys.stderr)
        return 2
    launch = [
        "launch",
        "sim",
        "--run-dir",
        str(run_dir),
        "--duration",
        str(args.timeout),
        "--speedup",
        str(args.speedup),
        "--guidance",
        args.guidance,
    ]
    for name in ("current", "misalignment", "seed", "mission"):
        value = getattr(args, name)
        if value is not None:
            launch += [f"--{name}", str(value)]
    if args.domain_id is not None:
        launch += ["--domain-id", str(args.domain_id)]
    print(
        f"morvarid demo: simulated survey, guidance {args.guidance}, speedup "
        f"{args.speedup:g}, run directory {run_dir}",
        flush=True,
    )
    t0 = time.monotonic()
    code = cli.main(launch)
    wall = time.monotonic() - t0
    bag = run_dir / "bag"
    completed = code == 0 and "guidance finished" in _launch_note(run_dir)
    if not bag.exists():
        print(f"morvarid demo: no bag was recorded (launch exit code {code})", file=sys.stderr)
        return code or 1
    print(
        f"\nmorvarid demo: the run took {wall:.0f} s of wall time; report of {bag}:\n", flush=True
    )
    rep = [str(bag)] + ([] if args.no_plots else ["--plots", str(run_dir / "plots")])
    rcode = report.main(rep)
    with open(run_dir / "report.json", "w") as out, contextlib.redirect_stdout(out):
        report.main([str(bag), "--json"])
    print("\nmorvarid demo: the survey product (morvarid bathy):\n", flush=True)
    from morvarid_report import bathy

    if bathy.main([str(bag), "--out", str(run_dir / "bathy")]) != 0:
        print("morvarid demo: morvarid bathy made no depth map (see above)", file=sys.stderr)
    if not completed:
        print(
            "morvarid demo: the mission did NOT complete (see the launcher output above)",
            file=sys.stderr,
        )
        return code or 1
    print(f"\nmorvarid demo: mission complete; plots, report.json and bathy/ in {run_dir}")
    return rcode


def _launch_note(run_dir: Path) -> str:
    """The launcher's own record of how the run ended (written by Launcher)."""
    path = run_dir / "launch_result.txt"
    return path.read_text() if path.exists() else ""
