"""A local Ray (2 CPUs) gives the process pool's table, with the code shipped to it.

Starts Ray's processes (raylet, workers): ``process`` tier; Ray is shut down in the
fixture even when the test fails.
"""

from __future__ import annotations

import json

import pyarrow.parquet as pq
import pytest
from morvarid_campaign.cli import run_campaign
from morvarid_campaign.runner import read_records, runtime_env
from morvarid_campaign.spec import spec_from_dict

pytestmark = pytest.mark.process


@pytest.fixture
def local_ray():
    """A local Ray of 2 CPUs carrying the campaign's code (``runtime_env``: py_modules)."""
    import ray

    ray.init(num_cpus=2, include_dashboard=False, runtime_env=runtime_env(), log_to_driver=False)
    try:
        yield ray
    finally:
        ray.shutdown()


@pytest.fixture
def ray_down():
    """Ray shut down after the test even if the runner's own shutdown was not reached."""
    import ray

    try:
        yield ray
    finally:
        if ray.is_initialized():
            ray.shutdown()


def test_ray_gives_the_pool_table(small_sweep, local_ray, tmp_path):
    d = small_sweep(replicates=1)
    del d["sweep"]["fixed"]["estimator"]
    d["sweep"]["parameters"]["estimator"] = [False, True]  # half with the EKF's seeded sensors
    spec = spec_from_dict(d)
    on_ray = run_campaign(spec, tmp_path / "ray", ray_address="auto", progress=False)
    assert local_ray.is_initialized()  # the caller's Ray is left to the caller
    pool = run_campaign(spec, tmp_path / "pool", workers=2, progress=False)
    assert on_ray["complete"] and on_ray["ok"] == 16
    assert on_ray["table_sha256"] == pool["table_sha256"]
    a = (tmp_path / "ray" / "results.csv").read_text().splitlines()
    b = (tmp_path / "pool" / "results.csv").read_text().splitlines()
    assert [r.rsplit(",", 1)[0] for r in a] == [r.rsplit(",", 1)[0] for r in b]  # all but wall_s
    # the tasks ran the code Ray's runtime environment shipped, not this checkout's
    codes = {r["code"] for r in read_records(tmp_path / "ray").values()}
    assert all("runtime_resources" in c and "py_modules" in c for c in codes), codes
    assert json.loads((tmp_path / "ray" / "summary.json").read_text())["failed"] == 0
    t = pq.read_table(tmp_path / "ray" / "results.parquet").to_pydict()
    ekf = [v for v, e in zip(t["ekf_pos_rms"], t["estimator"], strict=True) if e]
    assert len(ekf) == 8 and all(0.05 < v < 3.0 for v in ekf)  # the EKF ran, seeded


@pytest.mark.slow
def test_the_cli_starts_and_stops_its_own_local_ray(small_sweep, ray_down, tmp_path):
    import yaml
    from morvarid_campaign.cli import main

    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump(small_sweep(replicates=1)))
    out = tmp_path / "o"
    assert (
        main([str(spec), "--out", str(out), "--ray", "auto", "--workers", "2", "--no-progress"])
        == 0
    )
    assert not ray_down.is_initialized()
    recs = read_records(out).values()
    assert len(recs) == 8 and all("py_modules" in r["code"] for r in recs)
