"""System identification from simulated bags of known hulls (issue 18): the numbers.

Every bag here is SIMULATED (``morvarid_ident.scenarios``: the true hulls differ from
the defaults by 10-30 %, a 5 N / 3 N m sea the model does not have). Prints, per case:
each parameter's estimate, error against the truth, standard error and whether the
data identified it; what a plain survey cannot identify and what the excitation
(speed steps, 20/20 zig-zag, turning circles) adds; misalignment and current from a
survey with 2 deg misalignment in a 0.15 m/s cross current; ``resim`` divergence of a
validation manoeuvre with the identified and the default hull; the EKF's worst position
error in a 30 s GNSS outage with both. Baselines are measured in the same run (the
default hull), as ratios.

    .venv/bin/python bench/bench_ident.py
"""

from __future__ import annotations

import math
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import yaml
from morvarid_ident.data import read_bag
from morvarid_ident.fit import Spec, output_error
from morvarid_ident.identify import result_dict
from morvarid_ident.outage import outage_error
from morvarid_ident.resim import divergence, resim
from morvarid_model.params import MORVARID, MORVARID_COUPLED

from morvarid_ident import scenarios as sc
from morvarid_ident import simbag

HELD = ("dv2", "dv3", "dr2", "dr3")  # what no manoeuvre of these thrusters pins


def table(res, truth) -> tuple[int, int, int]:
    """Print the parameters; returns (identified, within 5 %, within 2 SE) counts."""
    n_id = n5 = n2 = 0
    print(f"  {'param':13s} {'true':>10s} {'estimate':>10s} {'err %':>7s} {'se':>9s} "
          f"{'err/se':>6s} identified")  # fmt: skip
    for n, v, se, ok in zip(res.names, res.theta, res.se, res.identified, strict=True):
        tv = truth.get(n, 0.0)
        err = 100 * (v - tv) / tv if tv else float("nan")
        z = (v - tv) / se if se > 0 else float("inf")
        if n == "misalignment":
            tv, v, se = math.degrees(tv), math.degrees(v), math.degrees(se)
        print(f"  {n:13s} {tv:10.4g} {v:10.4g} {err:7.2f} {se:9.3g} {z:6.2f} "
              f"{'yes' if ok else 'no'}")  # fmt: skip
        if ok and tv:
            n_id += 1
            n5 += abs(err) <= 5.0
            n2 += abs(z) <= 2.0
    print(f"  identified {n_id} (of the nonzero ones): within 5 % {n5}, within 2 se {n2}")
    print(f"  not identified: {', '.join(res.unidentified) or '(none)'}")
    return n_id, n5, n2


def truth_of(hull, mis=0.0, current=(0.0, 0.0)) -> dict:
    d = {n: getattr(hull, n) for n in Spec(model="coupled").names if hasattr(hull, n)}
    d.update(misalignment=mis, current_east=current[0], current_north=current[1])
    return d


def main() -> None:
    tmp = Path(tempfile.mkdtemp(prefix="bench_ident_"))
    t_all = time.perf_counter()
    bags = {}
    for name, kind, hull in (
        ("survey", "survey", sc.TRUE_DIAGONAL),
        ("excitation", "excitation", sc.TRUE_DIAGONAL),
        ("validation", "validation", sc.TRUE_DIAGONAL),
        ("coupled_excitation", "excitation", sc.TRUE_COUPLED),
        ("coupled_validation", "validation", sc.TRUE_COUPLED),
        ("coupled_excitation2", "coupled_excitation", sc.TRUE_COUPLED),
        ("calm_validation", "calm_validation", sc.TRUE_DIAGONAL),
        ("misaligned", "misaligned_survey", sc.TRUE_DIAGONAL),
        ("zigzag_mission", "zigzag_mission", sc.TRUE_DIAGONAL),
        ("circles_mission", "circles_mission", sc.TRUE_DIAGONAL),
    ):
        sc.write(tmp / name, kind, hull)
        bags[name] = read_bag(tmp / name)
    print(f"simulated bags written in {time.perf_counter() - t_all:.1f} s ({tmp})")

    fits = {}
    cases = (
        ("plain survey, diagonal hull", "survey", Spec(), truth_of(sc.TRUE_DIAGONAL)),
        ("excitation, diagonal hull", "excitation", Spec(), truth_of(sc.TRUE_DIAGONAL)),
        ("excitation, coupled hull (--model coupled)", "coupled_excitation",
         Spec(model="coupled", base=MORVARID_COUPLED), truth_of(sc.TRUE_COUPLED)),
        ("coupled hull, excitation + circles at 100 N + pivot turn (--model coupled)",
         "coupled_excitation2", Spec(model="coupled", base=MORVARID_COUPLED),
         truth_of(sc.TRUE_COUPLED)),
        ("the same, --fix dv2,dv3,dr2,dr3 (held at the defaults, 10-30 % off the truth)",
         "coupled_excitation2:held", Spec(model="coupled", base=MORVARID_COUPLED, fixed=HELD),
         truth_of(sc.TRUE_COUPLED)),
        ("survey, 2 deg misalignment, 0.15 m/s cross current (--current)", "misaligned",
         Spec(current=True), truth_of(sc.TRUE_DIAGONAL, math.radians(2.0), (0.0, -0.15))),
    )  # fmt: skip
    cases += (
        (
            "plain survey + the planner's zig-zag and circles missions (3 bags)",
            "survey+zigzag_mission+circles_mission",
            Spec(),
            truth_of(sc.TRUE_DIAGONAL),
        ),
    )
    for title, bag, spec, truth in cases:
        t0 = time.perf_counter()
        res = output_error(spec, [bags[b] for b in bag.split(":")[0].split("+")])
        fits[bag] = res
        print(f"\n== {title}: {res.segments} segments, {res.nfev} evaluations, "
              f"{time.perf_counter() - t0:.1f} s, condition {res.condition:.3g}")  # fmt: skip
        table(res, truth)
        if res.unidentified:
            print(f"  manoeuvres that would: {'; '.join(res.suggestions())}")
    r = fits["misaligned"]
    print(f"\nmisalignment {math.degrees(r.misalignment):.3f} deg (true 2.000, error "
          f"{abs(math.degrees(r.misalignment) - 2.0):.3f} deg); current "
          f"({r.current[0]:+.4f}, {r.current[1]:+.4f}) m/s (true (0, -0.15), error "
          f"{math.hypot(r.current[0], r.current[1] + 0.15):.4f} m/s)")  # fmt: skip

    print("\n== resim of the validation manoeuvre (not the one identified from), open loop;"
          " 'true' = the true hull itself (the floor the unmodelled sea sets)")  # fmt: skip
    for label, bag, res, true in (
        ("diagonal, sea", "validation", fits["excitation"], sc.TRUE_DIAGONAL),
        ("diagonal, calm", "calm_validation", fits["excitation"], sc.TRUE_DIAGONAL),
        ("coupled, sea", "coupled_validation", fits["coupled_excitation"], sc.TRUE_COUPLED),
    ):
        s = bags[bag]
        d_id = divergence(s, resim(s, res.hull, res.misalignment, res.gains))
        d_def = divergence(s, resim(s, MORVARID))
        d_true = divergence(s, resim(s, true))
        d_hull = divergence(s, resim(s, res.hull))  # eq 5's parameters, thrusters exact
        for t in d_id:
            ratio = d_def[t]["position_m"] / max(d_id[t]["position_m"], 1e-9)
            print(f"  {label} true hull, {t:4.0f} s: identified {d_id[t]['position_m']:7.2f} m, "
                  f"default {d_def[t]['position_m']:7.2f} m ({ratio:.0f}x), true "
                  f"{d_true[t]['position_m']:7.2f} m, identified hull without its thruster "
                  f"errors {d_hull[t]['position_m']:7.2f} m")  # fmt: skip
    print("  the diagonal hull in the sea over six sea seeds, at 60 s (validation manoeuvre):")
    for seed in range(1, 7):
        env = replace(sc.SEA, seed=seed)
        t, st, c = simbag.record_manoeuvre(sc.validation(), sc.TRUE_DIAGONAL, sc.THRUSTERS_150N,
                                           env)  # fmt: skip
        simbag.write_bag(tmp / f"val_seed{seed}", t, st, c)
        s = read_bag(tmp / f"val_seed{seed}")
        r = fits["excitation"]
        row = {k: divergence(s, resim(s, *h))[60.0]["position_m"] for k, h in (
            ("identified", (r.hull, r.misalignment, r.gains)), ("default", (MORVARID,)),
            ("true", (sc.TRUE_DIAGONAL,)))}  # fmt: skip
        print(f"    seed {seed}: identified {row['identified']:6.2f} m, default "
              f"{row['default']:6.2f} m, true {row['true']:6.2f} m")  # fmt: skip

    print("\n== EKF dead-reckoning a 30 s GNSS outage (60-90 s of the validation manoeuvre)")
    for label, true_hull, res in (
        ("diagonal", sc.TRUE_DIAGONAL, fits["excitation"]),
        ("coupled", sc.TRUE_COUPLED, fits["coupled_excitation"]),
    ):
        f = tmp / f"hull_{label}.yaml"
        f.write_text(yaml.safe_dump(result_dict(res, [label], True), sort_keys=False))
        e_id = outage_error(true_hull, str(f), sc.validation())
        e_def = outage_error(true_hull, "morvarid", sc.validation())
        print(f"  {label} true hull: worst error identified {e_id:.2f} m, default "
              f"{e_def:.2f} m ({e_def / e_id:.1f}x closer)")  # fmt: skip
    print(f"\ntotal {time.perf_counter() - t_all:.0f} s")


if __name__ == "__main__":
    main()
