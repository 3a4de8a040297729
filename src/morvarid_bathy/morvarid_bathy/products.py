"""The survey's files: soundings CSV, GeoTIFF and BAG grids, report.json.

Design notes: ``docs/design/bathy.md``, section ``morvarid_bathy.products``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from . import coverage, s44
from . import qc as qcmod
from .grid import Grid
from .pipeline import Soundings

NODATA_TIF = -9999.0
NODATA_BAG = 1.0e6

# column -> printf format
CSV_FORMATS = {
    "stamp": "%.6f",
    "ping_time": "%.6f",
    "published_depth": "%.4f",
    "published_offset": "%.4f",
    "raw_below_transducer": "%.4f",
    "temperature_c": "%.3f",
    "sound_speed_set": "%.2f",
    "sound_speed_mean": "%.3f",
    "sound_speed_correction": "%.4f",
    "below_transducer": "%.4f",
    "draft": "%.4f",
    "squat": "%.4f",
    "heave": "%.4f",
    "induced_heave": "%.4f",
    "depth_below_surface": "%.4f",
    "water_level": "%.4f",
    "depth": "%.4f",
    "east_map": "%.3f",
    "north_map": "%.3f",
    "lat": "%.9f",
    "lon": "%.9f",
    "easting": "%.3f",
    "northing": "%.3f",
    "yaw_deg": "%.3f",
    "roll_deg": "%.3f",
    "pitch_deg": "%.3f",
    "speed": "%.3f",
    "pose_gap": "%.3f",
    "pose_sigma": "%.3f",
    "tvu95": "%.4f",
    "thu95": "%.3f",
    "along_track_median": "%.4f",
    "disagree_residual": "%.4f",
}


def _fmt(fmt: str, v: float) -> str:
    if not math.isfinite(v):
        return ""
    s = fmt % v
    return "0" + s[2:] if s.startswith("-0") and float(s) == 0 else s


def write_soundings_csv(s: Soundings, path, simulated: bool) -> Path:
    p = Path(path)
    c = s.columns
    has_src = bool(s.sources) and "source_index" in c
    names = ["sounder"] + (["source"] if has_src else []) + list(CSV_FORMATS) + ["flags", "reason"]
    reasons = qcmod.reasons(c["flags"])
    lines = []
    if simulated:
        lines.append("# SIMULATED data (morvarid_sim): not a survey of a real seabed")
    lines.append("# depth: m below the chart datum, positive down; tvu95/thu95 at 95 % (IHO S-44)")
    lines.append(",".join(names))
    cols = [(k, CSV_FORMATS[k], c[k]) for k in CSV_FORMATS]
    sounders = [s.sounders[i] for i in c["sounder_index"]]
    for i in range(len(s)):
        row = [sounders[i]] + ([s.sources[c["source_index"][i]]] if has_src else [])
        row += [_fmt(f, float(a[i])) for _, f, a in cols]
        row += [str(int(c["flags"][i])), reasons[i]]
        lines.append(",".join(row))
    p.write_text("\n".join(lines) + "\n")
    return p


def _bands(grid: Grid):
    return [
        ("depth", grid.depth, "m below the chart datum, positive down"),
        ("uncertainty", grid.uncertainty, "m, 95 % (greater of mean TVU and 1.96 std)"),
        ("count", grid.count.astype(float), "soundings in the node"),
        ("std", grid.std, "m, weighted standard deviation"),
        ("shoalest", grid.shoalest, "m, shoalest sounding in the node"),
    ]


def write_geotiff(grid: Grid, path, crs, tags: dict, extra_bands=(), valid=None) -> Path:
    """``extra_bands``: more (name, array, unit) bands after the five of ``_bands``;
    ``valid``: the nodes that hold values (default: those with soundings)."""
    import rasterio
    from rasterio.transform import from_origin

    sp = grid.spec
    bands = _bands(grid) + list(extra_bands)
    profile = dict(
        driver="GTiff", width=sp.ncols, height=sp.nrows, count=len(bands), dtype="float32",
        crs=crs, transform=from_origin(sp.x0, sp.y1, sp.resolution, sp.resolution),
        nodata=NODATA_TIF, compress="deflate", predictor=3, tiled=False,
    )  # fmt: skip
    empty = grid.count == 0 if valid is None else ~np.asarray(valid, dtype=bool)
    with rasterio.Env(GDAL_NUM_THREADS="1"), rasterio.open(path, "w", **profile) as dst:
        for i, (name, arr, unit) in enumerate(bands, start=1):
            data = np.where(empty | ~np.isfinite(arr), NODATA_TIF, arr).astype("float32")
            dst.write(data, i)
            dst.set_band_description(i, name)
            dst.update_tags(i, unit=unit)
        dst.update_tags(**{k: str(v) for k, v in sorted(tags.items())})
    return Path(path)


def bag_available() -> bool:
    import rasterio

    with rasterio.Env() as env:
        return "BAG" in env.drivers()


def write_bag(grid: Grid, path, crs, chart_datum: str, date: str, abstract: str,
              fixed_times: bool = True) -> Path:  # fmt: skip
    """The grid as a BAG (GDAL's driver through rasterio), elevation positive up.

    HDF5 stamps each object header with the wall-clock time it was written and GDAL's
    BAG driver has no option to turn that off; with ``fixed_times`` those stamps are
    set to ``date`` afterwards (``fix_hdf5_times``) so a rerun gives the same bytes."""
    import time

    import rasterio
    from rasterio.transform import from_origin

    sp = grid.spec
    vert = (
        f'VERT_CS["{chart_datum}",VERT_DATUM["{chart_datum}",2005],'
        'UNIT["metre",1],AXIS["gravity-related height",UP]]'
    )
    empty = grid.count == 0
    elev = np.where(empty, NODATA_BAG, -grid.depth).astype("float32")
    unc = np.where(empty, NODATA_BAG, grid.uncertainty).astype("float32")
    profile = dict(
        driver="BAG", width=sp.ncols, height=sp.nrows, count=2, dtype="float32",
        crs=crs.to_wkt(), transform=from_origin(sp.x0, sp.y1, sp.resolution, sp.resolution),
        nodata=NODATA_BAG,
    )  # fmt: skip
    t_start = math.floor(time.time())
    with rasterio.open(
        path, "w", VAR_DATE=date[:10], VAR_DATETIME=date, VAR_VERT_WKT=vert,
        VAR_ABSTRACT=abstract, VAR_RES_UNIT="m", **profile,
    ) as dst:  # fmt: skip
        dst.write(elev, 1)
        dst.write(unc, 2)
    if fixed_times:
        fix_hdf5_times(path, t_start, math.ceil(time.time()), _epoch(date))
    return Path(path)


# An HDF5 version-1 object header's modification time message (type 0x0012, 8 bytes,
# no flags) and its body's version 1: the next 4 bytes are the seconds since 1970.
_MTIME_MESSAGE = bytes.fromhex("120008000000000001000000")


def fix_hdf5_times(path, t_from: int, t_to: int, fixed: int) -> int:
    """Set every HDF5 object modification time written in ``[t_from, t_to]`` to
    ``fixed`` (seconds since 1970); returns how many were set.

    Version-1 object headers (what GDAL's HDF5 writes with the library's default
    format) carry no checksum, so the 4-byte stamp can be rewritten in place. A
    message is taken only where the header's 8-byte alignment, its type/size/version
    bytes and a time inside the write's own window all agree."""
    import struct

    raw = bytearray(Path(path).read_bytes())
    n, at = 0, raw.find(_MTIME_MESSAGE)
    while at >= 0:
        k = at + len(_MTIME_MESSAGE)
        if at % 8 == 0 and k + 4 <= len(raw):
            (t,) = struct.unpack_from("<I", raw, k)
            if t_from <= t <= t_to:
                struct.pack_into("<I", raw, k, fixed)
                n += 1
        at = raw.find(_MTIME_MESSAGE, at + 1)
    if n:
        Path(path).write_bytes(bytes(raw))
    return n


def _epoch(date: str) -> int:
    import datetime as _dt

    d = _dt.datetime.fromisoformat(date.replace("Z", "+00:00"))
    if d.tzinfo is None:
        d = d.replace(tzinfo=_dt.UTC)
    return int(d.timestamp())


def grid_summary(grid: Grid) -> dict:
    cnt = grid.count[grid.count > 0]
    n_nodes = int(cnt.size)
    five = int(np.count_nonzero(cnt >= s44.MIN_SOUNDINGS_PER_NODE))
    return {
        "method": grid.method,
        "resolution_m": grid.spec.resolution,
        "size": [grid.spec.nrows, grid.spec.ncols],
        "nodes_with_data": n_nodes,
        "nodes_with_5_or_more": five,
        "share_nodes_with_5_or_more": five / n_nodes if n_nodes else float("nan"),
        "gridding_annex_met": bool(n_nodes and five / n_nodes >= s44.NODE_SHARE),
        "soundings_per_node": _stats(cnt.astype(float)),
    }


def summary(
    s: Soundings, grid: Grid | None, meta: dict, cube: Grid | None = None, cov: dict | None = None
) -> dict:
    """report.json: the S-44 Ed. 6 summary of a processed survey."""
    c = s.columns
    clean = s.clean
    flags = c["flags"]
    counts = {name: int(np.count_nonzero(flags & bit)) for name, bit in qcmod.FLAGS.items()}
    share = s44.shares(c["depth"], c["tvu95"], c["thu95"], clean)
    out = {
        **meta,
        "soundings": {
            "total": len(s),
            "clean": int(clean.sum()),
            "flagged": int((~clean).sum()),
            "flagged_by_reason": counts,
            "by_sounder": {
                name: int(np.count_nonzero(c["sounder_index"] == i))
                for i, name in enumerate(s.sounders)
            },
            "depth_m": _stats(c["depth"][clean]),
            "tvu95_m": _stats(c["tvu95"][clean]),
            "thu95_m": _stats(c["thu95"][clean]),
        },
        "s44": {
            "edition": "IHO S-44 Edition 6.0.0 (2020), Table 1",
            "share_within_order": share,
            "order_met_tvu": s44.order_met(share, "tvu"),
            "order_met_thu": s44.order_met(share, "thu"),
            "order_met_tvu_and_thu": s44.order_met(share, "both"),
            "rule": ">= 95 % of the clean soundings within the order's TVU (THU) at their depth",
        },
        "notes": list(s.notes),
    }
    q = out["s44"]
    if cov is not None:
        q["coverage"] = {
            **cov,
            "method": "union of the clean soundings' beam footprints (radius D tan(beam/2)) "
            "over the convex hull of the soundings",
            "order_allowed": coverage.order_allowed(cov["share"]),
        }
        names = [o.name for o in s44.ORDERS]
        parts = [q["order_met_tvu_and_thu"], q["coverage"]["order_allowed"]]
        q["order_met_overall"] = (
            None if None in parts else names[max(names.index(p) for p in parts)]
        )
    if grid is not None:
        out["grid"] = grid_summary(grid)
    if cube is not None:
        out["grid_cube"] = grid_summary(cube)
    return out


def _stats(a) -> dict:
    a = np.asarray(a, float)
    a = a[np.isfinite(a)]
    if not len(a):
        return {"n": 0}
    return {
        "n": int(len(a)),
        "min": float(a.min()),
        "mean": float(a.mean()),
        "median": float(np.median(a)),
        "p95": float(np.percentile(a, 95)),
        "max": float(a.max()),
    }


def write_json(obj: dict, path) -> Path:
    p = Path(path)
    p.write_text(json.dumps(_clean(obj), indent=2, sort_keys=True) + "\n")
    return p


def _clean(o):
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_clean(v) for v in o]
    if isinstance(o, float | np.floating):
        v = float(o)
        return v if math.isfinite(v) else None
    if isinstance(o, np.integer):
        return int(o)
    return o
