"""``morvarid bathy BAG... --out DIR``: the survey product from recorded bags.

Reads each bag with ``bag.BagReader``: ``sonar/<name>/depth`` (sensor_msgs/Range: the
receive stamp and the published depth), ``odometry/filtered`` (pose and its
covariance), ``imu/data`` (roll, pitch), ``sonar/water_temperature`` (MTW),
``gnss/fix`` (fix status); runs ``morvarid_bathy.pipeline`` with the vessel file
(``--config``, default the simulated boat's) and writes into DIR: ``soundings.csv``,
``grid.tif``, ``grid.bag`` (when GDAL has the BAG driver) and ``report.json``.

The map datum (the EKF's ``datum_lat``/``datum_lon``) comes from ``--datum``, else from
``morvarid_ekf/config/ekf.yaml``: the map frame of the bag must be the one the EKF ran
with.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from morvarid_bathy import (
    calibrate,
    coverage,
    cube,
    lines,
    pipeline,
    plots,
    products,
    qc,
    surface,
    vessel,
)
from morvarid_bathy import grid as gridmod
from morvarid_bathy.georef import AttitudeSeries, Geodesy, PoseSeries
from morvarid_common import contract as C
from morvarid_common.angles import roll_pitch_from_quaternion, yaw_from_quaternion
from morvarid_common.timeutil import stamp_or_log_time as _stamp

from morvarid_bag import bag as bagmod


def load_survey(path, vcfg: vessel.VesselConfig, datum=None) -> pipeline.SurveyData:
    """The chain's input from one bag (raises BagError when it has nothing to use). A bag
    without odometry/filtered (a field recording) is placed by its gnss/fix in ``datum``
    (``tracklines.fix_pose_rows``)."""
    with bagmod.BagReader(path) as reader:
        topics = {
            "odom": reader.find(C.ODOMETRY),
            "imu": reader.find(C.IMU_DATA),
            "temp": reader.find(C.SONAR_WATER_TEMPERATURE),
            "fix": reader.find(C.GNSS_FIX),
        }
        sonar = {name: reader.find(C.sonar_depth(name)) for name in vcfg.names}
        notes = []
        nmea_topic = reader.find(C.SONAR_NMEA)
        nmea_pings: dict = {}
        if not any(sonar.values()) and nmea_topic:
            nmea_pings = _nmea_pings(reader, nmea_topic, vcfg, notes)
        if not any(sonar.values()) and not nmea_pings:
            have = sorted(t for t in reader.types if "sonar" in t) or ["none"]
            raise bagmod.BagError(
                f"{reader.path}: no sonar/<name>/depth topics (nor DBT/DPT in sonar/nmea) for "
                f"the vessel file's sounders {vcfg.names} (sonar topics in the bag: "
                f"{', '.join(have)}); record them (the recorder's `topics` parameter) to "
                "process soundings"
            )
        rows: dict[str, list] = {k: [] for k in list(topics) + list(sonar)}
        if topics["odom"] is None:
            from . import tracklines

            rows["odom"] = tracklines.fix_pose_rows(reader, datum or default_datum())
            if not rows["odom"]:
                raise bagmod.BagError(f"{reader.path}: no odometry/filtered nor gnss/fix fixes "
                                      "to place soundings")  # fmt: skip
            notes.append("no odometry/filtered: soundings placed by gnss/fix (antenna position, "
                         "course over ground as heading)")  # fmt: skip
        wanted = {v: k for k, v in topics.items() if v} | {v: k for k, v in sonar.items() if v}
        for topic, log_ns, raw in reader.messages(wanted):
            key = wanted[topic]
            m = reader.decode(topic, raw)
            t = _stamp(m.header, log_ns)
            if key == "odom":
                p, c = m.pose.pose, m.pose.covariance
                q = p.orientation
                v = m.twist.twist.linear
                rows[key].append(
                    (t, p.position.x, p.position.y, q.x, q.y, q.z, q.w,
                     c[0], c[7], c[1], c[35], float(np.hypot(v.x, v.y)))
                )  # fmt: skip
            elif key == "imu":
                if m.orientation_covariance[0] >= 0:
                    q = m.orientation
                    rows[key].append((t, q.x, q.y, q.z, q.w))
            elif key == "temp":
                rows[key].append((t, m.temperature, m.variance))
            elif key == "fix":
                rows[key].append((t, m.status.status))
            else:
                if np.isfinite(m.range):
                    rows[key].append((t, m.range))
        simulated = reader.simulated
        name = str(reader.path)
    o = np.asarray(rows["odom"], dtype=float).reshape(-1, 12)
    if len(o) < 2:
        raise bagmod.BagError(f"{name}: fewer than two odometry/filtered messages")
    pose = PoseSeries(
        t=o[:, 0], x=o[:, 1], y=o[:, 2], yaw=yaw_from_quaternion(o[:, 3], o[:, 4], o[:, 5], o[:, 6]),
        var_x=o[:, 7], var_y=o[:, 8], cov_xy=o[:, 9], var_yaw=o[:, 10], speed=o[:, 11],
    )  # fmt: skip
    att = None
    if rows["imu"]:
        a = np.asarray(rows["imu"], dtype=float)
        r, p = roll_pitch_from_quaternion(a[:, 1], a[:, 2], a[:, 3], a[:, 4])
        att = AttitudeSeries(a[:, 0], r, p)
    else:
        notes.append("no imu/data orientation: roll and pitch taken as 0")
    temp = None
    if rows["temp"]:
        a = np.asarray(rows["temp"], dtype=float)
        temp = (a[:, 0], a[:, 1], a[:, 2])
    fixes = None
    if rows["fix"]:
        a = np.asarray(rows["fix"], dtype=float)
        fixes = (a[:, 0], a[:, 1])
    else:
        notes.append("no gnss/fix: the GNSS-quality flag is not checked")
    pings = {}
    for sname in vcfg.names:
        if rows[sname]:
            a = np.asarray(rows[sname], dtype=float)
            pings[sname] = (a[:, 0], a[:, 1])
    offsets = {}
    if nmea_pings:
        pings = nmea_pings
        offsets = {k: 0.0 for k in nmea_pings}  # depths below the transducer
    return pipeline.SurveyData(
        pings=pings, pose=pose, attitude=att, temperature=temp, fixes=fixes,
        simulated=simulated, source=name, notes=notes, published_offsets=offsets,
    )  # fmt: skip


_NO_DPT_OFFSET = -1000.0  # m: no sounder reports this DPT offset


def _nmea_pings(reader, topic: str, vcfg: vessel.VesselConfig, notes: list) -> dict:
    """Depths below the transducer from the raw DBT/DPT sentences of ``sonar/nmea``
    (each prefixed by sonar_node with a TAG block naming its sounder), through the
    replay's ``Reparser``: the drivers' own code (``morvarid_drivers.sonar``: DPT
    preferred, DBT when no DPT), the one mapping a replay uses too. The String messages
    carry no stamp: the bag's log time is the receive time."""
    from morvarid_bag.replay import Reparser

    from morvarid_drivers import sonar

    names = list(vcfg.names)
    k = len(names)
    # the depth below the transducer is the chain's input; a DPT's own offset field (the
    # driver's use_dpt_offset) is kept to check it against the draft, the configured
    # offset marking the sentences without one
    rp = Reparser({"sonar": {"names": names, "ports": ["bag"] * k,
                             "offsets": [_NO_DPT_OFFSET] * k, "use_dpt_offset": True}})  # fmt: skip
    out: dict[str, list] = {n: [] for n in names}
    dpt_offsets: dict[str, list] = {n: [] for n in names}
    for _, log_ns, raw in reader.messages([topic]):
        text = reader.decode(topic, raw).data.strip()
        for d in rp.outputs("sonar", text, log_ns * 1e-9)[1]:
            if isinstance(d, sonar.Depth):
                out[d.name].append((log_ns * 1e-9, d.below_transducer))
                if d.source == "DPT" and d.offset != _NO_DPT_OFFSET:
                    dpt_offsets[d.name].append(d.offset)
    cores = [rp.cores[f"sonar:{n}"].stats for n in names]
    bad = sum(c.rejected_total + sum(c.no_data.values()) for c in cores)
    notes.append("depths from the raw sonar/nmea DBT/DPT sentences (stamped at the bag's log time)")
    if bad:
        notes.append(f"sonar/nmea: {bad} sentences without a usable depth (no bottom or bad)")
    for n in names:
        if dpt_offsets[n]:
            off = float(np.median(dpt_offsets[n]))
            draft = vcfg.transducer(n).draft
            if off >= 0 and abs(off - draft) > 0.02:
                notes.append(f"{n}: the sounder's DPT offset {off:.2f} m differs from the vessel "
                             f"file's draft {draft:.2f} m; the vessel file's draft is used")  # fmt: skip
    return {
        n: (np.array([r[0] for r in v]), np.array([r[1] for r in v])) for n, v in out.items() if v
    }


def default_datum() -> tuple[float, float, float]:
    """The graph's datum (lat, lon, alt): its one home, ``contract.DEFAULT_DATUM``."""
    return tuple(float(v) for v in C.DEFAULT_DATUM)


def merge(parts: list[pipeline.Soundings], sources: list[str]) -> pipeline.Soundings:
    cols = {}
    for k in parts[0].columns:
        cols[k] = np.concatenate([p.columns[k] for p in parts])
    cols["source_index"] = np.concatenate(
        [np.full(len(p), i, dtype=np.int64) for i, p in enumerate(parts)]
    )
    notes = [
        f"{Path(src).name}: {n}" for p, src in zip(parts, sources, strict=True) for n in p.notes
    ]
    return pipeline.Soundings(cols, parts[0].sounders, notes, [Path(x).name for x in sources])


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="morvarid bathy",
        description="Georeferenced soundings, S-44 uncertainty, flags and depth grids from bags.",
    )
    p.add_argument("bags", nargs="+", metavar="BAG", help="bag directories (or their .mcap)")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--resolution", type=float, default=None,
                   help="grid node size, m (default: from the line spacing and the ping "
                   "density, morvarid_bathy.lines)")  # fmt: skip
    p.add_argument("--config", default="", help="vessel file (default: the simulated boat's)")
    p.add_argument("--datum", default="", help="LAT,LON[,H] of the map frame (default: ekf.yaml)")
    p.add_argument("--method", choices=("mean", "cube", "both"), default="both",
                   help="grids: uncertainty-weighted mean (grid.tif, grid.bag), CUBE "
                   "(grid_cube.tif), or both (default)")  # fmt: skip
    p.add_argument("--max-interpolation", type=float, default=30.0,
                   help="surface.tif: interpolate empty nodes up to this distance from data, m "
                   "(0: no surface)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print report.json to stdout")
    return p


def run(args) -> int:
    try:
        vcfg = vessel.load(args.config or vessel.default_path())
    except (vessel.VesselConfigError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.resolution is not None and not args.resolution > 0:
        print("error: --resolution must be > 0", file=sys.stderr)
        return 2
    try:
        from .tracklines import datum_of_bags  # a field bag's own datum

        datum = (
            tuple(float(v) for v in args.datum.split(","))
            if args.datum
            else datum_of_bags(args.bags) or default_datum()
        )
        if len(datum) == 2:
            datum = (*datum, 0.0)
        geo = Geodesy(*datum)
    except (ValueError, TypeError) as exc:
        print(f"error: --datum: {exc}", file=sys.stderr)
        return 2
    parts, sources, errors = [], [], []
    simulated = False  # the data's own label (the bags'), not the vessel file's
    for b in args.bags:
        try:
            data = load_survey(b, vcfg, datum)
            parts.append(pipeline.process(data, vcfg, geo, qc.QcConfig()))
            sources.append(data.source)
            simulated = simulated or data.simulated
        except (bagmod.BagError, ValueError) as exc:
            errors.append(str(exc))
            print(f"error: {exc}", file=sys.stderr)
    if not parts:
        print("error: no bag gave soundings; nothing written", file=sys.stderr)
        return 1
    s = merge(parts, sources)
    if vcfg.simulated and not simulated:
        print(
            "warning: recorded data processed with the simulated boat's vessel file (lever "
            "arms, drafts, latency are not this boat's): give --config",
            file=sys.stderr,
        )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    files = {"soundings": str(products.write_soundings_csv(s, out / "soundings.csv", simulated))}
    clean = s.clean & np.isfinite(s.columns["easting"])
    grid = cube_grid = cube_extra = None
    res_info = {"resolution_m": args.resolution, "rule": "given (--resolution)"}
    cross = None
    if clean.any():
        c = s.columns
        ex, no, z = c["easting"][clean], c["northing"][clean], c["depth"][clean]
        trk = (c["ping_time"][clean], ex, no, c["yaw_deg"][clean])
        if args.resolution is None:
            beam = np.array([t.beam_width_deg for t in vcfg.transducers])
            below = c["below_transducer"][clean]
            fp = float(
                np.median(2 * below * np.tan(np.radians(beam[c["sounder_index"][clean]]) / 2))
            )
            res_info = lines.default_resolution(*trk, c["sounder_index"][clean], fp)
        args.resolution = res_info["resolution_m"]
        cross = lines.crossings(*trk, z, c["tvu95"][clean])
        spec = gridmod.GridSpec.covering(ex, no, args.resolution)
        if args.method in ("mean", "both"):
            grid = gridmod.weighted_grid(ex, no, z, c["tvu95"][clean], spec)
        if args.method in ("cube", "both"):
            cube_grid, cube_extra = cube.cube_grid(
                ex, no, z, c["tvu95"][clean], c["thu95"][clean], spec
            )
    datum_name = vcfg.water_level.datum
    t0 = float(np.nanmin(s.columns["ping_time"]))
    import datetime as _dt

    date = _dt.datetime.fromtimestamp(int(t0), tz=_dt.UTC).strftime("%Y-%m-%dT%H:%M:%S")
    label = "SIMULATED data (morvarid_sim)" if simulated else "recorded data"
    tags = {
        "MORVARID_SOURCE": "simulated" if simulated else "recorded",
        "VERTICAL_DATUM": datum_name,
        "DEPTH_SIGN": "positive down (depth below the vertical datum)",
        "HORIZONTAL_CRS": f"{geo.crs_name} (EPSG:{geo.epsg})",
        "VESSEL": vcfg.name + (" (simulated boat's file)" if vcfg.simulated else ""),
        "GRID_METHOD": "uncertainty-weighted mean",
    }
    if cube_grid is not None:
        extra = [
            ("hypotheses", cube_extra["hypotheses"].astype(float), "CUBE depth hypotheses"),
            ("strength", cube_extra["strength"], "chosen hypothesis's share of the soundings"),
        ]
        files["geotiff_cube"] = str(
            products.write_geotiff(
                cube_grid,
                out / "grid_cube.tif",
                geo.crs,
                {**tags, "GRID_METHOD": cube_grid.method},
                extra,
            )  # fmt: skip
        )
    if grid is not None:
        files["geotiff"] = str(products.write_geotiff(grid, out / "grid.tif", geo.crs, tags))
        if products.bag_available():
            files["bag"] = str(
                products.write_bag(
                    grid,
                    out / "grid.bag",
                    geo.crs,
                    datum_name,
                    date,
                    f"{label}: Morvarid single-beam survey grid",
                )  # fmt: skip
            )
        else:
            s.notes.append("GDAL has no BAG driver here: grid.bag not written")
    meta = {
        "simulated": simulated,
        "label": label,
        "bags": sources,
        "bag_errors": errors,
        "vessel": {"name": vcfg.name, "file": vcfg.source, "simulated": vcfg.simulated},
        "datums": {
            "horizontal": f"{geo.crs_name} (EPSG:{geo.epsg})",
            "map_frame_origin": {"lat": geo.lat0, "lon": geo.lon0, "h": geo.h0},
            "vertical": datum_name,
            "water_level_source": vcfg.water_level.source,
            "sound_speed_source": vcfg.sound_speed.source,
        },
        "beam_width_deg": {t.name: t.beam_width_deg for t in vcfg.transducers},
        "files": files,
    }
    surf = None
    if grid is not None and args.max_interpolation > 0:
        surf = surface.interpolate(grid, args.max_interpolation)
        sgrid = gridmod.Grid(
            spec=grid.spec, depth=surf.depth, uncertainty=surf.uncertainty, count=grid.count,
            std=grid.std, shoalest=grid.shoalest,
            method="uncertainty-weighted mean + linear interpolation between lines",
        )  # fmt: skip
        extra = [
            ("interpolated", surf.interpolated.astype(float), "1: node filled by interpolation"),
            ("distance", surf.distance, "m to the nearest node with soundings"),
        ]
        files["geotiff_surface"] = str(
            products.write_geotiff(
                sgrid,
                out / "surface.tif",
                geo.crs,
                {**tags, "GRID_METHOD": sgrid.method},
                extra,
                valid=np.isfinite(surf.depth),
            )
        )
    cov = None
    if clean.any():
        c = s.columns
        beam = np.array([t.beam_width_deg for t in vcfg.transducers])[c["sounder_index"][clean]]
        radius = coverage.footprint_radius(c["below_transducer"][clean], beam)
        cov = coverage.insonified(c["easting"][clean], c["northing"][clean], radius)
        main = grid if grid is not None else cube_grid
        tx, ty = c["easting"][clean], c["northing"][clean]
        shown = main
        if surf is not None:
            shown = gridmod.Grid(spec=main.spec, depth=surf.depth, uncertainty=surf.uncertainty,
                                 count=main.count, std=main.std, shoalest=main.shoalest,
                                 method="weighted mean + interpolated")  # fmt: skip
        files["depth_png"] = str(
            plots.depth_map(shown, tx, ty, out / "depth.png", label, datum_name)
        )
        files["coverage_png"] = str(
            plots.coverage_map(main, tx, ty, out / "coverage.png", label, cov["share"])
        )
    report = products.summary(s, grid, meta, cube_grid, cov)
    report["resolution"] = res_info
    if cross is not None:
        report["cross_lines"] = cross
    try:
        ys = [t.lever_arm[1] for t in vcfg.transducers]
        report["calibration"] = {
            "draft": calibrate.draft_errors(s, ys),
            "note": "draft corrections from the three beams (add to the vessel file's "
            "drafts), relative to the median sounder; lines in both directions cancel the "
            "across-track slope",
        }
    except ValueError as exc:
        report["calibration"] = {"draft": None, "note": str(exc)}
    try:
        report["calibration"]["latency"] = calibrate.latency_from_reciprocal_lines(s)
    except ValueError as exc:
        report["calibration"]["latency"] = None
        report["calibration"]["latency_note"] = (
            f"{exc} (it needs the same ground run both ways over a steep slope)"
        )
    if surf is not None:
        n_i = int(surf.interpolated.sum())
        report["surface"] = {
            "method": "linear interpolation over the Delaunay triangulation of the data "
            "nodes; no extrapolation",
            "max_distance_m": surf.max_distance,
            "nodes_interpolated": n_i,
            "nodes_with_data": int((grid.count > 0).sum()),
            "distance_m": products._stats(surf.distance[surf.interpolated]),
            "uncertainty95_m": products._stats(surf.uncertainty[surf.interpolated]),
            "uncertainty_model": "sqrt(u_nearest^2 + (1.96 s(r))^2), s(r) the data nodes' "
            "RMS depth difference at lag r (not yet calibrated by leaving a line out)",
            "leave_one_line_out": _lolo(s, clean, grid.spec, surf.max_distance),
            "structure_function": {
                "lag_m": [round(float(v), 3) for v in surf.lags],
                "rms_difference_m": [
                    None if not np.isfinite(v) else round(float(v), 4) for v in surf.sigma_at_lag
                ],
            },  # fmt: skip
        }
    files["report"] = str(out / "report.json")
    # names, not paths: the same bag and configuration give the same report bytes
    report["files"] = {k: Path(v).name for k, v in files.items()}
    products.write_json(report, out / "report.json")
    if args.json:
        print(json.dumps(products._clean(report), indent=2, sort_keys=True))
    else:
        _print_summary(report, out)
    return 0


def _lolo(s, clean, spec, max_distance) -> dict:
    """Each line's nodes interpolated from the other soundings vs its own nodes."""
    c = s.columns
    m = clean & np.isfinite(c["easting"])
    line = surface.segment_lines(c["ping_time"][m], c["easting"][m], c["northing"][m],
                                 c["yaw_deg"][m])  # fmt: skip
    out = surface.leave_one_line_out(c["easting"][m], c["northing"][m], c["depth"][m],
                                     c["tvu95"][m], line, spec, max_distance)  # fmt: skip
    out["note"] = ("the line left out doubles the gap the surface spans (turn soundings stay "
                   "in); target 93-97 % inside the combined 95 % uncertainty")  # fmt: skip
    return out


def _print_summary(r: dict, out: Path) -> None:
    s, q = r["soundings"], r["s44"]
    print(f"{r['label']}: {len(r['bags'])} bag(s), vessel {r['vessel']['name']}")
    print(f"soundings: {s['total']} ({s['clean']} clean, {s['flagged']} flagged: "
          + ", ".join(f"{k} {v}" for k, v in s["flagged_by_reason"].items() if v) + ")")  # fmt: skip
    for name, v in q["share_within_order"].items():
        print(
            f"  S-44 {name:9s}: TVU {100 * (v['tvu'] or 0):5.1f} %  THU {100 * (v['thu'] or 0):5.1f} %"
        )
    print(f"order met: TVU {q['order_met_tvu']}, THU {q['order_met_thu']}, "
          f"both {q['order_met_tvu_and_thu']}")  # fmt: skip
    cov = q.get("coverage")
    if cov:
        print(f"coverage: {100 * (cov['share'] or 0):.1f} % insonified of "
              f"{cov['area_m2']:.0f} m^2: allows Order {cov['order_allowed']}; "
              f"overall: Order {q.get('order_met_overall')}")  # fmt: skip
    for g in (r.get("grid"), r.get("grid_cube")):
        if not g:
            continue
        print(f"grid ({g['method']}): {g['size'][0]} x {g['size'][1]} at {g['resolution_m']} m, "
              f"{g['nodes_with_data']} nodes with data, "
              f"{100 * (g['share_nodes_with_5_or_more'] or 0):.1f} % with >= 5 soundings")  # fmt: skip
    res = r.get("resolution")
    if res:
        print(f"resolution {res['resolution_m']:g} m ({res['rule']})")
    x = r.get("cross_lines")
    if x and x.get("soundings"):
        print(f"cross lines: {x['cross_lines']} against {x['main_lines']} main lines, "
              f"{x['soundings']} soundings at {len(x['crossings'])} crossings: main - cross "
              f"{100 * x['mean_m']:+.1f} cm, SD {100 * x['sd_m']:.1f} cm, "
              f"{100 * x['share_within_sqrt2_tvu_1a']:.1f} % within sqrt(2) TVU (Order 1a), "
              f"{100 * x['share_within_own_tvu']:.1f} % within their own combined TVU")  # fmt: skip
    cal = (r.get("calibration") or {}).get("draft")
    if cal:
        print("draft corrections from the three beams: " + ", ".join(
            f"{k} {100 * v['draft_correction_m']:+.1f} +- {100 * v['sigma_m']:.1f} cm"
            for k, v in cal.items()))  # fmt: skip
    lat = (r.get("calibration") or {}).get("latency")
    if lat:
        print(f"latency correction from reciprocal lines: {1000 * lat['latency_correction_s']:+.0f} "
              f"+- {1000 * lat['sigma_s']:.0f} ms ({lat['nodes']} common nodes)")  # fmt: skip
    sf = r.get("surface")
    if sf:
        lo = sf["leave_one_line_out"]
        print(f"surface: {sf['nodes_interpolated']} nodes interpolated; leave one line out: "
              f"{lo['nodes']} nodes, {100 * (lo['share_within'] or 0):.1f} % inside their 95 % "
              f"uncertainty")  # fmt: skip
    for k, v in r["files"].items():
        print(f"  {k}: {out / v}")


def main(argv=None) -> int:
    return run(build_parser().parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
