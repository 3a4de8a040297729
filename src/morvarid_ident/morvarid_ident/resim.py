"""``morvarid resim BAG [--hull hull.yaml]``: the bag's thrusts through the simulator, open loop.

From the bag's first recorded state, the recorded thrust commands drive eq 2 + 4 + 5
(``fit.simulate``: the thruster lag, the hull file's misalignment, gains and current);
printed is the distance between the simulated and the recorded position at 30, 60 and
120 s (and the yaw difference). Without ``--hull``: Morvarid's default hull.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np
from morvarid_bag.bag import BagError
from morvarid_model.params import MORVARID, HullParams, load_hull_file

from .data import Series, read_bag, series_thrust
from .fit import Spec, simulate

TIMES = (30.0, 60.0, 120.0)


def load_hull_doc(path) -> tuple[HullParams, float, tuple[float, float], tuple[float, float]]:
    """(hull, misalignment rad, (gain_port, gain_stbd), (current e, n)) of a hull file."""
    import yaml

    hull = load_hull_file(path)
    with open(path, encoding="utf-8") as fh:
        doc = yaml.safe_load(fh) or {}
    th = doc.get("thrusters") or {}
    cur = doc.get("current") or {}
    return (
        hull,
        math.radians(float(th.get("misalignment_deg", 0.0))),
        (float(th.get("gain_port", 1.0)), float(th.get("gain_stbd", 1.0))),
        (float(cur.get("east", 0.0)), float(cur.get("north", 0.0))),
    )


def resim(series: Series, hull: HullParams = MORVARID, misalignment=0.0, gains=(1.0, 1.0),
          current=(0.0, 0.0)) -> np.ndarray:  # fmt: skip
    """The open-loop simulated states (n, 6) on the series' grid."""
    spec = Spec(model=hull.model, current=True, base=hull)
    theta = spec.start()
    vals = {"misalignment": misalignment, "gain_diff": 0.5 * (gains[0] - gains[1]),
            "current_east": current[0], "current_north": current[1]}  # fmt: skip
    for n, v in vals.items():
        theta[spec.names.index(n)] = v
    thrust = series_thrust(series) * (0.5 * (gains[0] + gains[1]))
    return simulate(spec, theta[None], series.states[:1], thrust[None, :-1], series.dt)[0, 0]


def divergence(series: Series, sim: np.ndarray, times=TIMES) -> dict:
    """Position distance (m) and yaw difference (deg) at each time after the start."""
    out = {}
    for t in times:
        k = int(round(t / series.dt))
        if k >= len(sim):
            continue
        d = float(np.hypot(*(sim[k, :2] - series.states[k, :2])))
        out[t] = {"position_m": d, "yaw_deg": math.degrees(sim[k, 2] - series.states[k, 2])}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="morvarid resim", description=__doc__.splitlines()[0])
    ap.add_argument("bag")
    ap.add_argument("--hull", default=None, help="hull file (morvarid identify --out)")
    ap.add_argument("--source", choices=("auto", "truth", "odometry"), default="auto")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    try:
        series = read_bag(a.bag, a.source)
        if a.hull:
            hull, mis, gains, cur = load_hull_doc(a.hull)
        else:
            hull, mis, gains, cur = MORVARID, 0.0, (1.0, 1.0), (0.0, 0.0)
        div = divergence(series, resim(series, hull, mis, gains, cur))
    except (ValueError, OSError, BagError) as exc:
        print(f"morvarid resim: {exc}", file=sys.stderr)
        return 1
    if a.json:
        print(json.dumps({"hull": a.hull or "morvarid (default)", "divergence": div}))
        return 0
    print(f"resim of {a.bag} with {a.hull or 'the default hull'} ({series.source}):")
    for t, d in div.items():
        print(f"  after {t:5.0f} s: {d['position_m']:8.2f} m off the recorded track, "
              f"yaw {d['yaw_deg']:+7.1f} deg")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
