"""`morvarid bag info` on a bag without messages: no start or end time is made up."""

import subprocess
import sys

import yaml

from morvarid_bag import bag


def _info(path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "morvarid_bringup.cli", "bag", "info", str(path)],
        capture_output=True,
        text=True,
        timeout=60,
    )


def test_an_empty_bag_reports_no_start_time(tmp_path):
    w = bag.BagWriter(tmp_path / "empty")
    w.close()
    res = _info(tmp_path / "empty")
    assert res.returncode == 0, res.stderr
    assert "Start:             none (no messages)" in res.stdout
    assert "End:               none (no messages)" in res.stdout
    assert "Messages:          0" in res.stdout
    assert "1970" not in res.stdout and "2262" not in res.stdout


def test_rosbag2s_int64_max_start_of_an_empty_bag_is_not_a_date(tmp_path):
    # rosbag2 (and rosbags' writer) store INT64_MAX as the start of a bag with no message
    w = bag.BagWriter(tmp_path / "empty")
    w.close()
    meta_path = tmp_path / "empty" / "metadata.yaml"
    meta = yaml.safe_load(meta_path.read_text())
    meta["rosbag2_bagfile_information"]["starting_time"]["nanoseconds_since_epoch"] = 2**63 - 1
    meta_path.write_text(yaml.safe_dump(meta))
    res = _info(tmp_path / "empty")
    assert res.returncode == 0, res.stderr
    assert "Start:             none (no messages)" in res.stdout
    assert "2262" not in res.stdout
