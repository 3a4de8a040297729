"""Obstacles, shallow water and the geofence (issue 17), in the pure loop (SIMULATED).

Everything runs in the pure closed loop (``morvarid_guidance.closed_loop``: planner,
guidance, mixer, the 3-DOF hull simulator; no DDS) on bench/data/obstacle_survey.yaml
(three 80 m lines 20 m apart), the guidance fed the truth plus white noise (0.3 m,
0.01 rad, 0.02 m/s, 0.002 rad/s) and the obstacles as truth-fed tracks
(``closed_loop.truth_tracks``: every obstacle within 30 m), or with ``--lidar`` through
the simulated lidar, ultrasonic ring and obstacle_node's pure tracker (``LidarTracker``:
sections 1 and 5; 2-4 stay truth-fed). Distances are from the
TRUE track to the obstacle's edge.

1. survey: ``--seeds`` seeds, the law cycling search_ball, los, ilos, alos; a buoy
   (r 0.5 m) on line 1 at 40 +- 5 m along it (+- 0.5 m across) and a moored boat
   (r 2.5 m) beside the first turn (its edge 3.5-5.5 m off the arc's apex): collisions,
   the minimum distance to each against the safety radius, the rejoin distance (first
   point past the buoy's far edge where the true cross-track error is <= the gap
   tolerance 1.5 m, minus that edge) and the gap the guidance reports on line 1.
2. crossing: a vessel (r 2 m, 0.8-1.2 m/s North) crossing line 1 from starboard on a
   collision course (rule 15: give way, pass astern), and a head-on vessel on the
   line (rule 14: both to starboard): min distance, and the side (astern of the
   crosser when we cross its track; the head-on one left to port at the closest point).
3. shoal: a ridge across line 1 (6 m deep, 1.0 m at its crest; under-keel clearance
   0.65 m), the three simulated sounders (``morvarid_model.sounder.ping``, the sim's
   errors) into ``morvarid_bathy.live.LiveBathy`` (min_ukc 1.0 m, alarm_margin 0.5 m)
   into the mode arbiter (back_off): the true clearance under the sounders never below
   min_ukc, and how far it backs off.
4. geofence: at line 1's lead-out the auto command runs away (on East at 1.1 m/s); the time
   from the TRUE crossing of the fence (area + path + 20 m) to mode hold.
5. false alarms: the survey with no obstacles (``--seeds``): avoidance manoeuvres.

    nice -n 10 .venv/bin/python bench/bench_avoidance.py [--seeds 50] [--shoal-seeds 10]
    nice -n 10 .venv/bin/python bench/bench_avoidance.py --lidar   # sections 1 and 5
    nice -n 10 .venv/bin/python bench/bench_avoidance.py --current 0.2   # 1 in a current
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from morvarid_bathy import vessel
from morvarid_bathy.live import LiveBathy, LiveConfig
from morvarid_common.obstacles import Circle
from morvarid_control.arbiter import Arbiter, ArbiterConfig
from morvarid_guidance.avoidance import AvoidanceConfig
from morvarid_guidance.closed_loop import Noise, default_start, run_closed_loop
from morvarid_guidance.guidance import ALGORITHMS, Guidance, GuidanceConfig
from morvarid_guidance.mission import load_mission
from morvarid_guidance.mixer import Mixer, MixerConfig
from morvarid_guidance.planner import plan_survey
from morvarid_model.environment import EnvironmentParams
from morvarid_model.hull_sim import HullSimulator
from morvarid_model.params import MORVARID
from morvarid_model.thrusters import ThrusterParams
from morvarid_sim.sensors import sonar_position

from morvarid_model import sounder
from morvarid_sim.config import SimConfig

DATA = Path(__file__).resolve().parent / "data"
NOISE = Noise(0.3, 0.01, 0.02, 0.002)
AV = AvoidanceConfig()
KEEL = 0.35  # m, LiveConfig.keel_draft


def plan():
    return plan_survey(load_mission(DATA / "obstacle_survey.yaml"))


class LidarTracker:
    """The sensing half (SIMULATED): ``morvarid_sim`` lidar + ultrasonic ring on the true
    pose into ``morvarid_obstacles.pipeline.ObstaclePipeline`` (obstacle_node's pure
    core, fed the noisy pose the guidance gets); its confirmed tracks, the last ones
    kept when a scan is skipped."""

    def __init__(self, seed: int):  # noqa: D107
        from morvarid_obstacles.pipeline import ObstaclePipeline
        from morvarid_obstacles.tracker import TrackerConfig
        from morvarid_sim.obstacle_sensors import Lidar, UltrasonicRing

        from morvarid_sim.config import lidar_params, parse_mounts, ultrasonic_params

        sc = SimConfig()
        x, y, _, yaw = sc.lidar_mount
        mount = (x, y, math.radians(yaw))
        mounts = parse_mounts(sc.ultrasonic_mounts)
        self.lidar = Lidar(lidar_params(sc), mount, np.random.default_rng([seed, 200]))
        self.ring = UltrasonicRing(
            ultrasonic_params(sc), mounts, np.random.default_rng([seed, 201])
        )
        self.core = ObstaclePipeline(TrackerConfig(), mount, mounts)
        self.rng = np.random.default_rng([seed, 202])
        self.tracks: list = []

    def __call__(self, t, s, obstacles):
        x, y, psi, u, v, r = (float(a) for a in s[:6])
        c, sn = math.cos(psi), math.sin(psi)
        xn, yn = x + self.rng.normal(0, NOISE.position), y + self.rng.normal(0, NOISE.position)
        self.core.odometry(t, xn, yn, psi + self.rng.normal(0, NOISE.heading),
                           c * u - sn * v, sn * u + c * v, r)  # fmt: skip
        for i, rr in enumerate(self.ring.ranges((x, y, psi), obstacles, t)):
            self.core.ultrasonic(i, t, float(rr))
        p = self.lidar.params
        scan = self.lidar.scan((x, y, psi), obstacles, t)
        out = self.core.scan(t, scan, p.angle_min, p.angle_increment, p.range_min, p.range_max)
        if out is not None:
            self.tracks = out
        return self.tracks


def _lidar_tracker(seed: int):
    return LidarTracker(seed)


def survey(p, seeds: int, lidar: bool, current: float = 0.0) -> dict:
    rows = []
    for seed in range(seeds):
        # a cross current (North, the sign alternating with the seed), or none
        north = current if seed % 2 == 0 else -current
        env = EnvironmentParams(current_north=north, seed=seed) if current else None
        rng = np.random.default_rng(1000 + seed)
        law = ALGORITHMS[seed % 4]
        bx, by = 40.0 + rng.uniform(-5, 5), rng.uniform(-0.5, 0.5)
        mx, my = 108.0 + rng.uniform(-1, 1), 10.0 + rng.uniform(-2, 2)
        obs = [Circle(bx, by, 0.5, name="buoy"), Circle(mx, my, 2.5, name="moored boat")]
        tracker = _lidar_tracker(seed) if lidar else None
        r = run_closed_loop(p, law, obstacles=obs, noise=NOISE, seed=seed, tracker=tracker, env=env)
        on = (r.line == 0) & (r.segment_code == 2)
        xs, ys = r.xy[on, 0], r.xy[on, 1]
        past = np.flatnonzero((xs > bx + 0.5) & (np.abs(ys) <= AV.gap_tolerance))
        rejoin = float(xs[past[0]] - (bx + 0.5)) if past.size else math.inf
        g1 = [g for g in r.gaps if g["line"] == 1]
        listed = any(
            g["start_m"] < bx - 0.5 and (g["end_m"] is None or g["end_m"] > bx + 0.5) for g in g1
        )
        rows.append(
            dict(
                seed=seed,
                law=law,
                done=r.done_time is not None,
                d_buoy=float(r.obstacle_distance[0]),
                d_moored=float(r.obstacle_distance[1]),
                rejoin=rejoin,
                gap=g1[0] if g1 else None,
                listed=listed,
                gaps=len(r.gaps),
                manoeuvres=r.guidance.avoid.manoeuvres,
            )
        )
    return {"rows": rows}


def crossing(p, seeds: int, t_boat: float) -> dict:
    out = {"crossing": [], "head_on": []}
    for seed in range(seeds):
        rng = np.random.default_rng(2000 + seed)
        sp = rng.uniform(0.8, 1.2)
        xc = 40.0 + rng.uniform(-5, 5)
        dt = rng.uniform(-5, 5)
        t_hit = t_boat + (xc - 40.0) / 1.1 + dt
        law = ALGORITHMS[seed % 4]
        for kind in ("crossing", "head_on"):
            if kind == "crossing":
                ob = Circle(xc, -sp * t_hit, 2.0, 0.0, sp, "crossing vessel", "vessel")
            else:
                ob = Circle(xc + sp * t_hit, rng.uniform(-1, 1), 2.0, -sp, 0.0, "vessel", "vessel")
            r = run_closed_loop(p, law, obstacles=[ob], noise=NOISE, seed=seed, t_max=160.0)
            xy, psi = r.xy, r.states[:, 2]
            pos = np.array([(ob.at(t).x, ob.at(t).y) for t in r.t])
            d = np.hypot(*(pos - xy).T) - ob.radius
            i = int(np.argmin(d))
            rel = pos[i] - xy[i]
            port = math.cos(psi[i]) * rel[1] - math.sin(psi[i]) * rel[0] > 0
            if kind == "crossing":
                k = np.flatnonzero(xy[:, 0] >= xc)
                astern = bool(k.size and pos[k[0], 1] > xy[k[0], 1])  # it had passed ahead
                ok = astern and port
            else:
                ok = port
            out[kind].append(dict(seed=seed, law=law, d=float(d.min()), ok=bool(ok)))
    return out


def _arbiter_loop(p, seed: int, depth_fn=None, runaway_after_line=None, t_max=200.0):
    """Guidance -> mode arbiter -> mixer -> hull, sounders -> LiveBathy -> arbiter."""
    thr = ThrusterParams()
    sim = HullSimulator(
        hull=MORVARID, thrusters=thr, env=EnvironmentParams(seed=seed), dt=0.05, x0=default_start(p)
    )
    g = Guidance(replace(GuidanceConfig(), algorithm=ALGORITHMS[seed % 4]), MORVARID)
    g.set_plan(p, sim.state)
    mixer = Mixer(
        MixerConfig(max_thrust=thr.max_thrust, reverse_limit=thr.reverse_ratio * thr.max_thrust),
        MORVARID,
    )
    arb = Arbiter(ArbiterConfig())
    arb.set_geofence(p.area, p.points)
    vc = vessel.load(vessel.default_path())
    bathy = LiveBathy(vc, LiveConfig(min_ukc=1.0, alarm_margin=0.5, keel_draft=KEEL))
    sc = SimConfig()
    offs = {"port": sc.sonar_port_xy, "center": sc.sonar_center_xy, "stbd": sc.sonar_stbd_xy}
    errs = sc.sounder_errors()
    lat = {t.name: t.latency for t in vc.transducers}
    rng = np.random.default_rng(seed)
    rec = {k: [] for k in ("t", "s", "mode", "ukc", "alarm")}
    alarm, next_ping, runaway = False, 0.0, False
    while sim.t <= t_max:
        t, s = sim.t, sim.state.copy()
        m = s.copy()
        m[:2] += rng.normal(0.0, NOISE.position, 2)
        m[2] += rng.normal(0.0, NOISE.heading)
        c, sn = math.cos(s[2]), math.sin(s[2])
        vx, vy = c * s[3] - sn * s[4], sn * s[3] + c * s[4]
        bathy.odometry(t, m[0], m[1], m[2], 0.09, 0.09, 0.0, 1e-4, vx, vy)
        ukc = math.inf
        if depth_fn is not None:
            for off in offs.values():
                e, n = sonar_position(s[0], s[1], s[2], off)
                ukc = min(ukc, float(depth_fn(e, n)) - KEEL)
            if t + 1e-9 >= next_ping:
                next_ping += 1.0 / sc.sonar_rate
                for name, off in offs.items():
                    e, n = sonar_position(s[0], s[1], s[2], off)
                    below, _, _, _ = sounder.ping(
                        depth_fn, e, n, sc.sonar_transducer_depth, errs, rng.standard_normal(), rng
                    )
                    if math.isfinite(below):
                        bathy.sounding(name, t + lat[name], below + sc.sonar_transducer_depth)
                if bathy.alarm != alarm:
                    alarm = bathy.alarm
                    arb.shallow_water(t, alarm)
        out = g.update(t, m)
        if out.segment == "lead_out" and out.line == runaway_after_line:
            runaway = True
        if runaway:  # a guidance fault: on East at 1.1 m/s past the end of the line
            cmd = (
                g.speed_ctl.update(1.1, m[3], 0.1, m[4], m[5]),
                g.heading_ctl.update(0.0, m[2], m[5], 0.1, 0.0, m[3], m[4]),
            )
        else:
            cmd = (out.tau_u, out.tau_r)
        arb.command("auto", t, *cmd)
        arb.odometry(t, *m[:6], 0.3, 0.01)
        arb.gnss(t, True)
        a = arb.step(t)
        mixer.command(a.tau_u, a.tau_r, t)
        tp, ts = mixer.update(t)
        rec["t"].append(t)
        rec["s"].append(s)
        rec["mode"].append(a.mode)
        rec["ukc"].append(ukc)
        rec["alarm"].append(alarm)
        for _ in range(2):
            sim.step(tp, ts)
    return {k: np.asarray(v) for k, v in rec.items()}, arb


def shoal(p, seeds: int) -> list[dict]:
    rows = []
    for seed in range(seeds):
        xr = 55.0 + np.random.default_rng(3000 + seed).uniform(-5, 5)

        def depth(e, n, xr=xr):  # a ridge across line 1 (along North), 1.0 m at its crest
            e = np.asarray(e, float)
            return 6.0 - 5.0 * np.exp(-(((e - xr) / 25.0) ** 2)) + 0.0 * np.asarray(n, float)

        rec, arb = _arbiter_loop(p, seed, depth_fn=depth, t_max=200.0)
        back = rec["mode"] == "back_off"
        k0 = int(np.argmax(back)) if back.any() else None
        xs = rec["s"][:, 0]
        st = arb.status(float(rec["t"][-1]))
        rows.append(
            dict(
                seed=seed,
                triggered=k0 is not None,
                ukc_min=float(np.min(rec["ukc"])),
                ukc_alarm=float(rec["ukc"][k0]) if k0 is not None else math.nan,
                x_alarm=float(xs[k0]) if k0 is not None else math.nan,
                x_max=float(xs.max()),
                backed=float(xs[k0:].max() - xs[-1]) if k0 is not None else 0.0,
                phase=(st["back_off"] or {}).get("phase"),
                ridge=xr,
            )
        )
    return rows


def geofence(p, seeds: int) -> list[dict]:
    rows = []
    for seed in range(seeds):
        rec, arb = _arbiter_loop(p, seed, runaway_after_line=0, t_max=185.0)
        pts = np.asarray(p.points)
        fence = arb.fence
        xy = rec["s"][:, :2]
        inside = np.array([fence.distance(x, y) < 0.0 for x, y in xy])
        out = np.array(
            [
                min(fence.distance(x, y), float(np.min(np.hypot(pts[:, 0] - x, pts[:, 1] - y))))
                > arb.cfg.geofence_margin
                for x, y in xy
            ]
        )
        out &= np.cumsum(inside) > 0  # after it was once inside the area
        k = int(np.argmax(out)) if out.any() else None
        hold = np.flatnonzero(rec["mode"] == "hold")
        dt = float(rec["t"][hold[0]] - rec["t"][k]) if (k is not None and hold.size) else math.nan
        rows.append(dict(seed=seed, crossed=k is not None, dt=dt))
    return rows


def false_alarms(p, seeds: int, lidar: bool) -> list[tuple[int, int, int]]:
    """(manoeuvres, samples avoiding, most tracks at once) per seed, no obstacles."""
    n = []
    for seed in range(seeds):
        tracker = _lidar_tracker(seed) if lidar else None
        r = run_closed_loop(
            p, ALGORITHMS[seed % 4], obstacles=[], noise=NOISE, seed=seed, tracker=tracker
        )
        n.append((r.guidance.avoid.manoeuvres, int(r.avoiding.sum()), int(r.n_tracks.max())))
    return n


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--shoal-seeds", type=int, default=10)
    ap.add_argument("--lidar", action="store_true", help="tracks through the simulated lidar")
    ap.add_argument("--current", type=float, default=0.0,
                    help="section 1 in a cross current of this speed, m/s (North / South "
                    "alternating with the seed)")  # fmt: skip
    args = ap.parse_args(argv)
    p = plan()
    c0 = time.perf_counter()
    r0 = run_closed_loop(p, "alos", t_max=150.0)
    t_boat = float(r0.t[np.flatnonzero((r0.line == 0) & (r0.xy[:, 0] >= 40.0))[0]])
    src = "lidar + tracker" if args.lidar else "truth-fed tracks"
    print(f"SIMULATED; pure loop; {src}; safety radius {AV.safety_radius:g} m, "
          f"influence {AV.influence_radius:g} m, gap tolerance {AV.gap_tolerance:g} m")  # fmt: skip

    s = survey(p, args.seeds, args.lidar, args.current)["rows"]
    db = np.array([r["d_buoy"] for r in s])
    dm = np.array([r["d_moored"] for r in s])
    rj = np.array([r["rejoin"] for r in s])
    cur = f", cross current +-{args.current:g} m/s" if args.current else ""
    print(f"\n1. survey, buoy on line 1 + moored boat beside turn 1{cur}: {len(s)} seeds "
          f"(laws cycling {', '.join(ALGORITHMS)})")  # fmt: skip
    print(f"   missions done {sum(r['done'] for r in s)}/{len(s)}; collisions "
          f"{int(np.sum(np.minimum(db, dm) < 0))}")  # fmt: skip
    print(f"   min distance to the buoy  {db.min():.2f} m (median {np.median(db):.2f}); "
          f">= safety radius in {int(np.sum(db >= AV.safety_radius))}/{len(s)}")  # fmt: skip
    print(f"   min distance to the moored boat {dm.min():.2f} m (median {np.median(dm):.2f}); "
          f">= safety radius in {int(np.sum(dm >= AV.safety_radius))}/{len(s)}")  # fmt: skip
    print(f"   rejoined (|true cte| <= {AV.gap_tolerance:g} m) after the buoy's far edge: max "
          f"{rj.max():.1f} m, median {np.median(rj):.1f} m; within 10 m in "
          f"{int(np.sum(rj <= 10.0))}/{len(s)} (over: seeds "
          f"{[r['seed'] for r in s if r['rejoin'] > 10.0]})")  # fmt: skip
    print(f"   gap on line 1 covering the buoy listed in {sum(r['listed'] for r in s)}/{len(s)}; "
          f"gaps per run max {max(r['gaps'] for r in s)}")  # fmt: skip
    for law in ALGORITHMS:
        sub = [r for r in s if r["law"] == law]
        if sub:
            print(f"     {law:<11} n {len(sub):>2}  buoy min {min(r['d_buoy'] for r in sub):.2f} "
                  f"moored min {min(r['d_moored'] for r in sub):.2f}  rejoin max "
                  f"{max(r['rejoin'] for r in sub):.1f} m  gap e.g. {sub[0]['gap']}")  # fmt: skip

    if args.lidar:  # sections 2-4 do not depend on the sensing: run without --lidar
        _false_alarm_section(p, args, src)
        print(f"\nwall {time.perf_counter() - c0:.0f} s")
        return 0

    cr = crossing(p, args.seeds, t_boat)
    for kind, rule in (("crossing", "rule 15: give way, astern"), ("head_on", "rule 14: to stbd")):
        rows = cr[kind]
        d = np.array([r["d"] for r in rows])
        print(f"\n2. {kind} vessel ({rule}): {len(rows)} seeds: on the rules' side in "
              f"{sum(r['ok'] for r in rows)}/{len(rows)}; min distance {d.min():.2f} m "
              f"(median {np.median(d):.2f}); >= safety radius in "
              f"{int(np.sum(d >= AV.safety_radius))}/{len(rows)}; not on the rules' side: seeds "
              f"{[r['seed'] for r in rows if not r['ok']]}")  # fmt: skip

    sh = shoal(p, args.shoal_seeds)
    print(f"\n3. shoal across line 1 (crest 1.0 m deep, UKC 0.65 m), min_ukc 1.0 m + alarm "
          f"margin 0.5 m, back_off {ArbiterConfig().back_off_distance:g} m: "
          f"{len(sh)} seeds")  # fmt: skip
    print(f"   triggered {sum(r['triggered'] for r in sh)}/{len(sh)}; true UKC min over the run "
          f"{min(r['ukc_min'] for r in sh):.2f} m (>= 1.0 in "
          f"{sum(r['ukc_min'] >= 1.0 for r in sh)}/{len(sh)}); at the alarm "
          f"{np.nanmin([r['ukc_alarm'] for r in sh]):.2f}-{np.nanmax([r['ukc_alarm'] for r in sh]):.2f} m")  # fmt: skip
    print(f"   backed off {min(r['backed'] for r in sh):.1f}-{max(r['backed'] for r in sh):.1f} m "
          f"from the farthest point; final phase "
          f"{sorted({str(r['phase']) for r in sh})}")  # fmt: skip

    gf = geofence(p, args.shoal_seeds)
    dts = np.array([r["dt"] for r in gf])
    print(f"\n4. geofence (area + path + {ArbiterConfig().geofence_margin:g} m), runaway after "
          f"line 1: {len(gf)} seeds: crossed {sum(r['crossed'] for r in gf)}/{len(gf)}; hold "
          f"after the true crossing in {np.nanmin(dts):.2f}-{np.nanmax(dts):.2f} s "
          f"(<= 2 s in {int(np.sum(dts <= 2.0))}/{len(gf)})")  # fmt: skip

    _false_alarm_section(p, args, src)
    print(f"\nwall {time.perf_counter() - c0:.0f} s")
    return 0


def _false_alarm_section(p, args, src: str) -> None:
    fa = false_alarms(p, args.seeds, args.lidar)
    print(f"\n5. no obstacles ({src}): {len(fa)} seeds: avoidance manoeuvres "
          f"{sum(m for m, _, _ in fa)} (runs with any: {sum(1 for m, a, _ in fa if m or a)}); "
          f"samples avoiding {sum(a for _, a, _ in fa)}; tracks at once max "
          f"{max(k for _, _, k in fa)}")  # fmt: skip


if __name__ == "__main__":
    raise SystemExit(main())
