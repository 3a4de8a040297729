"""The survey product of a SIMULATED run against the simulator's truth (issue 14).

``python bench/bathy_truth.py RUN_DIR`` reads ``RUN_DIR/bathy`` (``morvarid bathy``'s
soundings.csv, grid_cube.tif) and the run's bag (``sim/ground_truth``) and prints: the
share of the clean soundings' errors inside their own TVU (depth minus the seabed
under the true transducer position at the ping time) and THU (placed minus true
transducer position), the bias, the grid nodes inside their uncertainty and (nodes with
>= 5 soundings) within Special Order TVU of the truth. The seabed
and the sounder geometry are the simulator's defaults (morvarid_sim.config.SimConfig):
run it on runs made with them.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np


def main(argv=None) -> int:
    argv = argv if argv is not None else sys.argv[1:]
    import rasterio
    from morvarid_common import contract as C
    from morvarid_sim.engine import build_models

    from morvarid_bag import bag as bagmod
    from morvarid_sim.config import SimConfig

    run = Path(argv[0])
    cfg = SimConfig()
    seabed = build_models(cfg)[2]
    rows = list(csv.DictReader(line for line in open(run / "bathy" / "soundings.csv")
                               if not line.startswith("#")))  # fmt: skip
    col = {k: np.array([r[k] for r in rows]) for k in ("sounder", "reason")}
    num = {k: np.array([float(r[k] or "nan") for r in rows])
           for k in ("ping_time", "east_map", "north_map", "depth", "tvu95", "thu95", "flags", "pose_sigma")}  # fmt: skip
    gt = []
    with bagmod.BagReader(run / "bag") as reader:
        topic = reader.find(C.SIM_GROUND_TRUTH)
        for _, _, raw in reader.messages([topic]):
            m = reader.decode(topic, raw)
            q = m.pose.pose.orientation
            yaw = np.arctan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y**2 + q.z**2))
            gt.append((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9,
                       m.pose.pose.position.x, m.pose.pose.position.y, yaw))  # fmt: skip
    g = np.array(gt)
    t = num["ping_time"]
    x, y = np.interp(t, g[:, 0], g[:, 1]), np.interp(t, g[:, 0], g[:, 2])
    yaw = np.interp(t, g[:, 0], np.unwrap(g[:, 3]))
    mounts = {"port": cfg.sonar_port_xy, "center": cfg.sonar_center_xy, "stbd": cfg.sonar_stbd_xy}
    lx = np.array([mounts[s][0] for s in col["sounder"]])
    ly = np.array([mounts[s][1] for s in col["sounder"]])
    tx = x + np.cos(yaw) * lx - np.sin(yaw) * ly
    ty = y + np.sin(yaw) * lx + np.cos(yaw) * ly
    ok = (num["flags"] == 0) & (t > g[0, 0]) & (t < g[-1, 0])
    dz = num["depth"] - seabed.depth(tx, ty)
    dh = np.hypot(num["east_map"] - tx, num["north_map"] - ty)
    print(f"{ok.sum()} clean soundings of {len(t)} (SIMULATED run {run})")
    print(f"vertical: bias {100 * dz[ok].mean():+.2f} cm, SD {100 * dz[ok].std():.2f} cm, "
          f"{100 * np.mean(np.abs(dz[ok]) <= num['tvu95'][ok]):.1f} % inside their TVU "
          f"(mean {100 * num['tvu95'][ok].mean():.1f} cm)")  # fmt: skip
    from morvarid_bathy import s44

    special = np.abs(dz[ok]) <= s44.order("Special").tvu(num["depth"][ok])
    print(f"  {100 * special.mean():.1f} % within Special Order TVU of the truth")
    ex, ny = (num["east_map"] - tx)[ok], (num["north_map"] - ty)[ok]
    print(f"  per axis: East error mean {ex.mean():+.3f} m RMS {np.sqrt(np.mean(ex**2)):.3f} m, "
          f"North mean {ny.mean():+.3f} m RMS {np.sqrt(np.mean(ny**2)):.3f} m; the EKF's "
          f"sigma per axis (median) {np.median(num['pose_sigma'][ok]):.3f} m")  # fmt: skip
    print(f"horizontal: RMS {np.sqrt(np.mean(dh[ok] ** 2)):.2f} m, "
          f"{100 * np.mean(dh[ok] <= num['thu95'][ok]):.1f} % inside their THU "
          f"(mean {num['thu95'][ok].mean():.2f} m)")  # fmt: skip
    import pymap3d
    from morvarid_bathy.georef import Geodesy
    from morvarid_report.bathy import default_datum
    from pyproj import Transformer

    geo = Geodesy(*default_datum())
    to_ll = Transformer.from_crs(geo.crs, "EPSG:4326", always_xy=True)

    def nodes(path, band_extra=None):
        with rasterio.open(path) as ds:
            depth, unc, count = ds.read(1), ds.read(2), ds.read(3)
            sel = depth != ds.nodata
            if band_extra is not None:
                names = list(ds.descriptions)
                sel &= ds.read(names.index(band_extra) + 1) == 1
            rr, cc = np.nonzero(sel)
            ex, ny = rasterio.transform.xy(ds.transform, rr, cc)
        lon, lat = to_ll.transform(np.asarray(ex), np.asarray(ny))
        e, n, _ = pymap3d.geodetic2enu(lat, lon, 0.0, geo.lat0, geo.lon0, geo.h0)
        return depth[rr, cc] - seabed.depth(e, n), unc[rr, cc], e, n, count[rr, cc], depth[rr, cc]

    for name, label, band in (("grid.tif", "weighted-mean grid", None),
                              ("grid_cube.tif", "CUBE grid", None),
                              ("surface.tif", "interpolated nodes", "interpolated")):  # fmt: skip
        path = run / "bathy" / name
        if path.exists():
            err, unc, e, n, count, depth = nodes(path, band)
            print(f"{label}: {len(err)} nodes, error RMS {100 * np.sqrt(np.mean(err**2)):.1f} cm, "
                  f"{100 * np.mean(np.abs(err) <= unc):.1f} % inside their 95 % uncertainty "
                  f"(median {100 * np.median(unc):.1f} cm)")  # fmt: skip
            if band is None:
                five = count >= 5
                special = np.abs(err[five]) <= s44.order("Special").tvu(depth[five])
                print(f"  nodes with >= 5 soundings: {five.sum()}, {100 * special.mean():.1f} % "
                      "within Special Order TVU of the truth")  # fmt: skip
            # the seabed's bumps (features of known size) within 2.5 sigma, and elsewhere
            near = np.zeros(len(err), dtype=bool)
            for be, bn, _, bs in seabed.params.bumps if hasattr(seabed, "params") else ():
                near |= np.hypot(e - be, n - bn) < 2.5 * bs
            if near.any() and (~near).any():
                print(f"  on the bumps {near.sum()} nodes {100 * np.mean(np.abs(err[near]) <= unc[near]):.1f} %"
                      f", elsewhere {100 * np.mean(np.abs(err[~near]) <= unc[~near]):.1f} %")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
