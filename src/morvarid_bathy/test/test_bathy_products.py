"""The files: GeoTIFF and BAG reopen with CRS, nodata and depth sign; the same input
gives the same bytes; the chain against a known (simulated) seabed."""

from __future__ import annotations

import hashlib
import time

import numpy as np
import pytest
import rasterio
from morvarid_bathy import georef, grid, pipeline, products, s44, synthetic, vessel

DATUM = (36.856451, 53.369, 0.0)


@pytest.fixture(scope="module")
def sim_vessel():
    return vessel.load(vessel.default_path())


def _make(sim_vessel, out, seed=2):
    geo = georef.Geodesy(*DATUM)
    data, truth = synthetic.SyntheticSurvey(seed=seed).make(sim_vessel)
    s = pipeline.process(data, sim_vessel, geo)
    c = s.columns
    ok = s.clean
    spec = grid.GridSpec.covering(c["easting"][ok], c["northing"][ok], 2.0)
    g = grid.weighted_grid(
        c["easting"][ok], c["northing"][ok], c["depth"][ok], c["tvu95"][ok], spec
    )
    out.mkdir(parents=True, exist_ok=True)
    tags = {"MORVARID_SOURCE": "simulated", "VERTICAL_DATUM": sim_vessel.water_level.datum}
    products.write_soundings_csv(s, out / "soundings.csv", simulated=True)
    products.write_geotiff(g, out / "grid.tif", geo.crs, tags)
    products.write_bag(g, out / "grid.bag", geo.crs, sim_vessel.water_level.datum,
                       "2026-01-01T00:00:00", "SIMULATED test grid")  # fmt: skip
    products.write_json(products.summary(s, g, {"simulated": True}), out / "report.json")
    return s, g, truth


@pytest.fixture(scope="module")
def made(sim_vessel, tmp_path_factory):
    out = tmp_path_factory.mktemp("bathy")
    return (out, *_make(sim_vessel, out))


def test_geotiff_reopens_with_utm_crs_nodata_and_depth_positive_down(made):
    out, s, g, _ = made
    with rasterio.open(out / "grid.tif") as ds:
        assert ds.crs.to_epsg() == 32639
        assert ds.nodata == products.NODATA_TIF
        assert ds.descriptions[:4] == ("depth", "uncertainty", "count", "std")
        depth = ds.read(1, masked=True)
        assert depth.mask.any() and (~depth.mask).any()
        assert 5.0 < float(depth.mean()) < 8.0  # the shelf is 6-6.9 m deep: positive down
        assert np.allclose(depth.filled(np.nan), g.depth, equal_nan=True, atol=1e-5)
        assert ds.tags()["MORVARID_SOURCE"] == "simulated"
        assert ds.transform.a == 2.0 and ds.transform.e == -2.0


def test_bag_reopens_with_elevation_positive_up_and_the_chart_datum(made):
    out, s, g, _ = made
    # the locked rasterio wheel bundles a GDAL with the BAG driver: its absence is a fault
    assert products.bag_available(), "the installed GDAL has no BAG driver"
    with rasterio.open(out / "grid.bag") as ds:
        assert ds.driver == "BAG"
        assert ds.nodata == products.NODATA_BAG
        assert "UTM zone 39N" in ds.crs.to_wkt()
        assert "water level at survey time" in ds.crs.to_wkt()
        elev = ds.read(1, masked=True)
        assert float(elev.mean()) < 0  # elevation = -depth
        assert np.allclose(-elev.filled(np.nan), g.depth, equal_nan=True, atol=1e-5)


def test_same_input_gives_byte_identical_files(sim_vessel, made, tmp_path):
    out, *_ = made
    _make(sim_vessel, tmp_path)
    for name in ("soundings.csv", "grid.tif", "report.json"):
        a = hashlib.sha256((out / name).read_bytes()).hexdigest()
        b = hashlib.sha256((tmp_path / name).read_bytes()).hexdigest()
        assert a == b, f"{name} differs between two runs of the same input"
    for name in ("grid.bag",):
        a = hashlib.sha256((out / name).read_bytes()).hexdigest()
        b = hashlib.sha256((tmp_path / name).read_bytes()).hexdigest()
        assert a == b, f"{name} differs between two runs of the same input"


def _next_second():
    t0 = int(time.time())
    while int(time.time()) == t0:  # a condition: the wall clock's second has turned
        time.sleep(0.02)


def test_bag_bytes_repeat_once_hdf5s_object_times_are_fixed(made, tmp_path):
    _, _, g, _ = made
    geo = georef.Geodesy(*DATUM)
    args = (geo.crs, "LAT", "2026-01-01T00:00:00", "SIMULATED test grid")
    raw = []
    for k in range(2):  # without the fix: HDF5 stamps the wall clock, the bytes differ
        _next_second()
        raw.append(products.write_bag(g, tmp_path / f"raw{k}.bag", *args, fixed_times=False))
    assert raw[0].read_bytes() != raw[1].read_bytes()
    fixed = []
    for k in range(2):
        _next_second()
        fixed.append(products.write_bag(g, tmp_path / f"fixed{k}.bag", *args))
    assert fixed[0].read_bytes() == fixed[1].read_bytes()
    # only the 4-byte stamps differ from the raw file, and it still reads as a BAG
    a, b = raw[0].read_bytes(), fixed[0].read_bytes()
    diff = [i for i in range(len(a)) if a[i] != b[i]]
    assert len(a) == len(b) and 0 < len(diff) <= 4 * 8
    with rasterio.open(fixed[0]) as x, rasterio.open(raw[0]) as y:
        assert x.driver == "BAG" and np.array_equal(x.read(), y.read())
        assert x.crs == y.crs and x.transform == y.transform


def test_csv_has_every_correction_and_the_simulated_label(made):
    out, s, *_ = made
    lines = (out / "soundings.csv").read_text().splitlines()
    assert lines[0].startswith("# SIMULATED")
    header = lines[2].split(",")
    for col in ("raw_below_transducer", "sound_speed_correction", "draft", "squat", "heave",
                "induced_heave", "water_level", "depth", "easting", "northing", "tvu95",
                "thu95", "flags", "reason"):  # fmt: skip
        assert col in header
    assert len(lines) - 3 == len(s)


def test_soundings_match_the_known_seabed_within_their_tvu(made, sim_vessel):
    _, s, g, truth = made
    c = s.columns
    errs, tvus = [], []
    for k, name in enumerate(sim_vessel.names):
        m = c["sounder_index"] == k
        errs.append(c["depth"][m] - truth[name]["depth"])
        tvus.append(c["tvu95"][m])
    err, tvu = np.concatenate(errs), np.concatenate(tvus)
    assert abs(err.mean()) < 0.01  # no bias
    assert np.mean(np.abs(err) <= tvu) >= 0.95
    special = s44.order("Special").tvu(c["depth"])
    assert np.mean(np.abs(err) <= special) >= 0.95
    rep = products.summary(s, g, {})
    assert rep["s44"]["order_met_tvu"] in ("Exclusive", "Special")  # Special or stricter
