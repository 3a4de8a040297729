"""``morvarid identify BAG... --out hull.yaml``: the hull of eq 5 measured from bags.

Reads each bag (``data.read_bag``), fits (``fit.output_error``: equation-error first
guess, output-error refinement), prints the estimates with standard errors and the
identifiability report, and writes a hull file: ``hull:`` (the HullParams fields, what
the simulator's and the EKF's ``hull`` parameter loads), ``thrusters:``, ``current:``
and ``identification:`` (standard errors, correlations, what was not identified).
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np
from morvarid_bag.bag import BagError

from .data import read_bag, smoothed
from .fit import SIGMA_ODOMETRY, Result, Spec, output_error


def result_dict(res: Result, bags: list[str], simulated: bool) -> dict:
    """The hull file's content (plain types)."""
    from morvarid_model.params import hull_to_dict

    gp, gs = res.gains
    ce, cn = res.current
    params = {
        n: {"value": float(v), "se": float(se), "identified": bool(ok)}
        for n, v, se, ok in zip(res.names, res.theta, res.se, res.identified, strict=True)
    }
    return {
        "source": "simulated" if simulated else "recorded",
        "hull": hull_to_dict(res.hull),
        "thrusters": {
            "misalignment_deg": math.degrees(res.misalignment),
            "gain_port": gp,
            "gain_stbd": gs,
        },  # fmt: skip
        "current": {"east": ce, "north": cn},
        "identification": {
            "bags": bags,
            "model": res.spec.model,
            "segments": res.segments,
            "parameters": params,
            "held": {n: float(getattr(res.spec.base, n)) for n in res.spec.fixed},
            "correlation": {
                "names": list(res.names),
                "matrix": np.round(res.corr, 3).tolist(),
            },  # fmt: skip
            "condition_number": res.condition,
            "unidentified": res.unidentified,
            "suggested_manoeuvres": res.suggestions(),
            "near_null_directions": [
                {"relative_singular_value": s, "combination": c} for s, c in res.null_directions
            ],  # fmt: skip
            "rms_residual": dict(
                zip(("x", "y", "psi", "u", "v", "r"), map(float, res.rms), strict=True)
            ),  # fmt: skip
        },
    }


def report_lines(res: Result) -> list[str]:
    """The printed table and the identifiability report."""
    out = [f"model {res.spec.model}: {res.segments} segments, condition number "
           f"{res.condition:.3g}", f"{'parameter':14s} {'estimate':>11s} {'std err':>10s} "
           f"{'first guess':>11s}  identified"]  # fmt: skip
    for n, v, se, g, ok in zip(res.names, res.theta, res.se, res.first_guess, res.identified,
                               strict=True):  # fmt: skip
        if n == "misalignment":
            v, se, g = math.degrees(v), math.degrees(se), math.degrees(g)
            n = "misalign (deg)"
        out.append(f"{n:14s} {v:11.5g} {se:10.3g} {g:11.5g}  {'yes' if ok else 'NO'}")
    if res.unidentified:
        out.append("not identified by these data: " + ", ".join(res.unidentified))
        for s, comb in res.null_directions:
            out.append(f"  near-null direction (s/s_max {s:.1e}): "
                       + " ".join(f"{w:+.2f} {n}" for n, w in comb.items()))  # fmt: skip
        out.append("manoeuvres that would: " + "; ".join(res.suggestions()))
    else:
        out.append("every parameter identified")
    if res.spec.fixed:
        out.append("held at the default hull's values (not estimated): "
                   + ", ".join(f"{n} {getattr(res.spec.base, n):.5g}" for n in res.spec.fixed))  # fmt: skip
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="morvarid identify", description=__doc__.splitlines()[0])
    ap.add_argument("bags", nargs="+", help="bag directories")
    ap.add_argument("--out", default="hull.yaml", help="hull file to write (default hull.yaml)")
    ap.add_argument("--model", choices=("diagonal", "coupled"), default="diagonal")
    ap.add_argument("--current", action="store_true", help="estimate a constant current")
    ap.add_argument(
        "--source",
        choices=("auto", "truth", "odometry"),
        default="auto",
        help="states from the truth topic (simulated bags), the odometry or auto",
    )
    ap.add_argument("--segment", type=float, default=20.0, help="output-error segment, s")
    ap.add_argument(
        "--prior",
        type=float,
        default=0.5,
        help="relative sigma of the prior on the default hull (0: none)",
    )
    ap.add_argument(
        "--smooth",
        type=float,
        default=2.0,
        help="Savitzky-Golay window (s) for odometry states (0: none; truth: none)",
    )
    ap.add_argument(
        "--fix",
        default="",
        metavar="TERMS",
        help="hull terms held at the default hull's values, comma separated (e.g. "
        "dv2,dv3,dr2,dr3: what no manoeuvre of the boat pins)",
    )
    ap.add_argument(
        "--held-sigma",
        type=float,
        default=0.5,
        help="relative uncertainty of the --fix terms, carried into the others' standard "
        "errors (default 0.5)",
    )
    ap.add_argument(
        "--free-start",
        action="store_true",
        help="estimate each segment's start state too (slower; for EKF states, whose "
        "single samples carry the EKF's own errors; with odometry the fit then weighs "
        "u and v, the EKF's model, 50x less)",
    )
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    a = ap.parse_args(argv)
    try:
        series = [read_bag(b, a.source) for b in a.bags]
        series = [s if s.source.endswith("ground_truth") else smoothed(s, a.smooth)
                  for s in series]  # fmt: skip
        from morvarid_model.params import MORVARID, MORVARID_COUPLED

        odo = not any(s.source.endswith("ground_truth") for s in series)
        fixed = tuple(x.strip() for x in a.fix.split(",") if x.strip())
        spec = Spec(model=a.model, current=a.current, fixed=fixed,
                    base=MORVARID_COUPLED if a.model == "coupled" else MORVARID)  # fmt: skip
        res = output_error(spec, series, segment=a.segment, prior=a.prior,
                           held_sigma=a.held_sigma, free_start=a.free_start,
                           sigma=SIGMA_ODOMETRY if odo and a.free_start else None)  # fmt: skip
    except (ValueError, OSError, BagError) as exc:
        print(f"morvarid identify: {exc}", file=sys.stderr)
        return 1
    doc = result_dict(res, list(a.bags), all(s.simulated for s in series))
    import yaml

    with open(a.out, "w", encoding="utf-8") as fh:
        if doc["source"] == "simulated":
            fh.write("# identified from simulated bags\n")
        yaml.safe_dump(doc, fh, sort_keys=False)
    if a.json:
        print(json.dumps(doc, indent=1))
    else:
        print("\n".join(report_lines(res)))
        print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
