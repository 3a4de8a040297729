#!/usr/bin/env python3
"""Regenerate the four SIMULATED re-enactments of the paper's Caspian trials in bags/.

Each run is the real node graph (``morvarid launch sim``: the simulated hull, the four
drivers on its pseudo-terminals, EKF, planner, guidance, mixer, mode arbiter, shore
link, recorder) on the paper's field mission (three 150 m lines 25 m apart, 1.1 m/s)
with the paper's guidance (``--guidance search_ball``), on a leased ROS domain id, in
sim time at ``--speedup``. The per-run settings below (a water current across the
lines, a thruster misalignment and a compass error) are chosen so the paper algorithm
shows Table 3's pattern; ``bags/README.md`` explains the choice and gives each run's
report beside Table 3. Everything here is simulated and labelled so: the bag metadata
(``morvarid.source: simulated`` and the settings in ``custom_data``), the directory
names (``sim_caspian_runN``) and the README.

    .venv/bin/python bags/make_bags.py                 # all four runs, then the table
    .venv/bin/python bags/make_bags.py --runs 2 3      # only some runs
    .venv/bin/python bags/make_bags.py --preview       # pure closed loop only (seconds)
    .venv/bin/python bags/make_bags.py --table         # the table of the existing bags

``--preview`` runs the same settings through ``morvarid_guidance.closed_loop`` (no ROS,
the truth state fed to the guidance, the compass error added to its heading): that is
how the settings were found; the real graph adds the EKF and the sensor noise.

A run's recording keeps what ``morvarid report`` and ``morvarid replay`` need (the
plan, the estimate, the truth at 5 Hz, the thruster commands, the guidance's
cross-track error, the sensor topics the EKF uses) and leaves out the bulk
(diagnostics, the raw sentences, the echo sounders), with lowered rates (``COMMON_SETS``)
so each bag stays under 5 MB. With the default ``--out`` the tables are also written
between the markers of ``bags/README.md``.

The bags hold the estimate of the EKF as it was when they were made: regenerate them
after a change of the EKF or the graph (``test_report_replay_fidelity`` replays one
and fails when the replayed EKF no longer reproduces the recorded estimate).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
MAX_BYTES = 5_000_000

# Recorded topics (relative names): what the report and the replay need. Left out for
# size: diagnostics, the raw sentences (gnss/nmea, compass/nmea, imu/raw), the echo
# sounders, the other guidance and control outputs. The bag's size is mostly messages
# (each one costs its compressed bytes plus 16 bytes of MCAP message index), so the
# rates below (COMMON_SETS) matter more than the topics.
TOPICS = (
    "mission/plan",
    "mission/path",
    "odometry/filtered",
    "sim/ground_truth",
    "thrusters/port/thrust",
    "thrusters/stbd/thrust",
    "guidance/cross_track_error",
    "gnss/fix",
    "gnss/vel",
    "compass/heading",
    "imu/data",
)

# Paper Table 3 (metres; the digest's reading): per run, per line (mean, SD, RMSE) in
# the fixed North-positive frame of the paper's plots.
TABLE3 = {
    1: ((-5.267, 0.348, 5.324), (2.635, 0.320, 2.665), (-5.174, 0.464, 5.225)),
    2: ((-4.705, 0.470, 4.736), (1.108, 0.347, 1.165), (-4.415, 0.297, 4.432)),
    3: ((-1.588, 0.500, 1.669), (0.825, 0.393, 0.915), (-1.869, 0.625, 1.975)),
    4: ((-3.093, 0.519, 3.144), (1.204, 0.544, 1.324), (-2.961, 0.398, 2.992)),
}


@dataclass(frozen=True)
class Run:
    """One simulated re-enactment (SI; compass error in degrees, clockwise +)."""

    number: int
    current_north: float  # m/s, + North (across the W-E lines)
    compass_bias_deg: float  # the compass reads the true heading plus this (clockwise +)
    misalignment_deg: float  # thrust line yaw, + CCW
    seed: int
    current_east: float = 0.0
    current_var: float = 0.05  # m/s, amplitude of the slow current variation per axis
    current_var_period: float = 150.0  # s

    @property
    def name(self) -> str:
        return f"sim_caspian_run{self.number}"

    def sets(self) -> list[str]:
        """``--set`` items of this run beyond the profile's named options."""
        return [
            f"sim_hull.compass_bias_deg={self.compass_bias_deg}",
            f"sim_hull.current_var_amplitude={self.current_var}",
            f"sim_hull.current_var_period={self.current_var_period}",
            # (the profile's --seed option takes one value for two parameters)
            f"sim_hull.noise_seed={self.seed}",
            f"sim_hull.env_seed={self.seed}",
        ]

    def labels(self) -> dict:
        return {
            "morvarid.scenario": f"simulated_reenactment_of_paper_caspian_trial_{self.number}",
            "morvarid.sim.current_en_mps": f"{self.current_east:g}/{self.current_north:g}",
            "morvarid.sim.current_var_mps": f"{self.current_var:g}",
            "morvarid.sim.current_var_period_s": f"{self.current_var_period:g}",
            "morvarid.sim.compass_bias_deg": f"{self.compass_bias_deg:g}",
            "morvarid.sim.thruster_misalignment_deg": f"{self.misalignment_deg:g}",
            "morvarid.sim.seed": str(self.seed),
            "morvarid.guidance": "search_ball",
            "morvarid.replay_sets": ";".join(EKF_SETS),
        }


# Settings shared by the four runs (``--set``), beyond the paper's mission and guidance:
# - the EKF's water-current states on: a crew surveying in a known set turns them on;
#   without them the EKF cannot explain the boat's crab angle into the current (up to
#   20 deg here) and its position leaves the truth by metres (2.8 m RMS in a trial);
# - the EKF's thrust-line bias states off: the bags were made before those states existed
#   (and became a default, issue 12); pinned so that this script and a replay with the
#   bag's replay_sets give the filter that made them (regenerating all four with the
#   new default did not fit in that change; when they are regenerated, drop this);
#   likewise q_current=1e-06, the current's random walk when they were made (1e-8 by
#   default since issue 12's calm-water fix);
# - rates lowered so that a bag stays under 5 MB: the estimate at 10 Hz (default 20)
#   and only from the EKF's timer (publish_on_gnss off), the IMU at 10 Hz (default 50),
#   the truth at 5 Hz (default 50), the thrust from the mixer's 20 Hz timer only
#   (publish_on_command off: no extra message per command);
# - large MCAP chunks (better compression).
# A replay must run the EKF with the same EKF settings: they are in the bag's
# custom_data as morvarid.replay_sets (``;``-separated ``--set`` items).
EKF_SETS = (
    "ekf.water_current=true",
    "ekf.rate=10.0",
    "ekf.publish_on_gnss=false",
    "ekf.thrust_bias=false",
    "ekf.q_current=1e-06",
)
COMMON_SETS = (
    *EKF_SETS,
    "sim_hull.imu_rate=10.0",
    "sim_hull.ground_truth_rate=5.0",
    "mixer.publish_on_command=false",
    "mixer.rate=20.0",
    "recorder.chunk_size_kb=16384",
    "recorder.chunk_interval=120.0",
    "recorder.flush_period=30.0",
)

RUNS = {
    r.number: r
    for r in (
        Run(1, current_north=-0.38, compass_bias_deg=-6.6, misalignment_deg=2.0, seed=11),
        Run(2, current_north=-0.29, compass_bias_deg=-8.9, misalignment_deg=2.0, seed=12),
        Run(3, current_north=-0.13, compass_bias_deg=-2.3, misalignment_deg=2.0, seed=13,
            current_var=0.06),
        Run(4, current_north=-0.22, compass_bias_deg=-4.7, misalignment_deg=2.0, seed=14,
            current_var=0.06),
    )
}  # fmt: skip


# --------------------------------------------------------------------------- preview
def preview(run: Run, frame: str = "port") -> list[tuple[float, float]]:
    """(mean, SD) per line of the pure closed loop with ``run``'s settings."""
    import numpy as np
    from morvarid_guidance.guidance import Guidance
    from morvarid_guidance.line_stats import line_statistics
    from morvarid_guidance.mission import load_mission
    from morvarid_guidance.planner import plan_survey
    from morvarid_guidance.planner_node import resolve_mission_file
    from morvarid_model.environment import EnvironmentParams
    from morvarid_model.thrusters import ThrusterParams

    from morvarid_guidance import closed_loop

    bias = -math.radians(run.compass_bias_deg)  # clockwise compass error -> ENU yaw error

    class BiasedGuidance(Guidance):
        def update(self, t, meas):
            m = np.array(meas, dtype=float)
            m[2] += bias
            return super().update(t, m)

    plan = plan_survey(load_mission(resolve_mission_file("caspian_field.yaml")))
    saved = closed_loop.Guidance
    closed_loop.Guidance = BiasedGuidance
    try:
        res = closed_loop.run_closed_loop(
            plan,
            "search_ball",
            thrusters=ThrusterParams(misalignment=math.radians(run.misalignment_deg)),
            env=EnvironmentParams(
                current_east=run.current_east,
                current_north=run.current_north,
                current_var_amplitude=run.current_var,
                current_var_period=run.current_var_period,
                seed=run.seed,
            ),
            seed=run.seed,
        )
    finally:
        closed_loop.Guidance = saved
    lines = np.where(res.segment_code == 2, res.line, -1)
    return [
        (s.mean, s.sd) for s in line_statistics(res.xy, plan, lines, skip_start=10.0, frame=frame)
    ]


# --------------------------------------------------------------------------- real graph
def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def launch_run(run: Run, out_dir: Path, speedup: float, work: Path, timeout: float) -> Path:
    """Run the real graph for ``run``; move its bag to ``out_dir/run.name``; return it."""
    from morvarid_common.testing import allocate_domain_id

    run_dir = work / run.name
    if run_dir.exists():
        shutil.rmtree(run_dir)
    labels = ",".join(f"{k}={v}" for k, v in run.labels().items())
    cmd = [
        str(ROOT / ".venv" / "bin" / "morvarid"),
        "launch",
        "sim",
        "--run-dir",
        str(run_dir),
        "--no-status",
        "--guidance",
        "search_ball",
        "--current",
        f"{run.current_east},{run.current_north}",
        "--misalignment",
        str(run.misalignment_deg),
        "--speedup",
        str(speedup),
        "--duration",
        str(timeout),
        "--set",
        f"recorder.topics={','.join(TOPICS)}",
        "--set",
        f"recorder.custom_data={labels}",
    ]
    for item in (*COMMON_SETS, *run.sets()):
        cmd += ["--set", item]
    with allocate_domain_id() as lease:
        cmd += ["--domain-id", str(lease.domain_id), "--shore-port", str(_free_port())]
        print(f"[{run.name}] domain {lease.domain_id}: {' '.join(cmd[1:])}", flush=True)
        t0 = time.monotonic()
        code = subprocess.call(cmd, env=dict(os.environ, PYTHONUNBUFFERED="1"))
        wall = time.monotonic() - t0
    note = (
        (run_dir / "launch_result.txt").read_text().strip()
        if (run_dir / "launch_result.txt").exists()
        else ""
    )
    print(f"[{run.name}] launch exit {code} after {wall:.0f} s wall: {note}", flush=True)
    if code != 0 or "guidance finished" not in note:
        raise SystemExit(f"{run.name}: the mission did not complete (exit {code}); see {run_dir}")
    target = out_dir / run.name
    if target.exists():
        shutil.rmtree(target)
    shutil.copytree(run_dir / "bag", target)
    size = sum(p.stat().st_size for p in target.iterdir())
    print(f"[{run.name}] bag {target}: {size / 1e6:.2f} MB", flush=True)
    if size > MAX_BYTES:
        print(f"[{run.name}] WARNING: bag larger than {MAX_BYTES / 1e6:.1f} MB", flush=True)
    return target


# --------------------------------------------------------------------------- table
BEGIN, END = "<!-- bag-table:begin -->", "<!-- bag-table:end -->"


def bag_table(out_dir: Path, numbers) -> str:
    """Markdown tables: each bag's settings and size, and its report beside Table 3.

    The report's numbers are from the boat's estimate (``odometry/filtered``) in the
    project's port convention (+ to port of each line's direction), the convention in
    which this reproduction matches Table 3's printed signs (see README.md).
    """
    from morvarid_report import report

    settings = [
        "| run | bag | size (MB) | current N (m/s) | variation (m/s, period s) "
        "| compass error (deg) | misalignment (deg) | seed | sim duration (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    rows = [
        "| run | line | dir | mean | SD | RMSE | min | max | Table 3 mean | Table 3 SD "
        "| Table 3 RMSE | true mean | EKF pos RMS |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for n in numbers:
        run = RUNS[n]
        path = out_dir / run.name
        if not path.exists():
            continue
        size = sum(p.stat().st_size for p in path.iterdir()) / 1e6
        data = report.load_run(path)
        rep = report.analyse(data)
        dur = float(data.est.t[-1] - data.est.t[0]) if data.est is not None else float("nan")
        settings.append(
            f"| {n} | `{run.name}/` | {size:.2f} | {run.current_north:+.3f} | "
            f"{run.current_var:g}, {run.current_var_period:g} | {run.compass_bias_deg:+g} | "
            f"{run.misalignment_deg:+g} | {run.seed} | {dur:.0f} |"
        )
        for ln in rep.lines:
            m, sd, rmse = TABLE3[n][ln.index]
            s = ln.estimate
            rows.append(
                f"| {n} | {ln.index + 1} | {ln.direction} | {s.mean:+.3f} | {s.sd:.3f} | "
                f"{s.rmse:.3f} | {s.min:+.3f} | {s.max:+.3f} | {m:+.3f} | {sd:.3f} | "
                f"{rmse:.3f} | {ln.truth.mean:+.3f} | {ln.position_error.rms:.3f} |"
            )
    return "\n".join(settings) + "\n\n" + "\n".join(rows)


def write_readme_table(text: str, readme: Path = HERE / "README.md") -> bool:
    """Put ``text`` between the table markers of bags/README.md; False if no markers."""
    if not readme.exists():
        return False
    doc = readme.read_text()
    if BEGIN not in doc or END not in doc:
        return False
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    readme.write_text(f"{head}{BEGIN}\n{text}\n{END}{tail}")
    return True


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, nargs="+", default=sorted(RUNS), choices=sorted(RUNS))
    ap.add_argument("--out", type=Path, default=HERE, help="where the bags go (bags/)")
    ap.add_argument("--speedup", type=float, default=3.0, help="sim time per wall second (3)")
    ap.add_argument("--timeout", type=float, default=1500.0, help="wall s before giving up")
    ap.add_argument("--work", type=Path, default=None, help="run directories (default: temp)")
    ap.add_argument("--preview", action="store_true", help="pure closed loop only")
    ap.add_argument("--table", action="store_true", help="only print the table of the bags")
    args = ap.parse_args(argv)
    if args.preview:
        for n in args.runs:
            stats = preview(RUNS[n])
            got = "  ".join(f"{m:+.2f}/{s:.2f}" for m, s in stats)
            want = "  ".join(f"{m:+.2f}/{s:.2f}" for m, s, _ in TABLE3[n])
            print(f"run {n} (simulated, pure closed loop) mean/SD per line: {got}")
            print(f"run {n} Table 3                          mean/SD per line: {want}")
        return 0
    if not args.table:
        work = args.work or Path(tempfile.mkdtemp(prefix="morvarid-bags-"))
        work.mkdir(parents=True, exist_ok=True)
        for n in args.runs:
            launch_run(RUNS[n], args.out, args.speedup, work, args.timeout)
        print(json.dumps({"work": str(work)}))
    table = bag_table(args.out, sorted(RUNS))
    print(table)
    if args.out == HERE and write_readme_table(table):
        print(f"table written into {HERE / 'README.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
