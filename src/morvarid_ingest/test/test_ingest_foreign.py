"""Other boats' ROS 2 bags (sqlite3 and MCAP, written here with rosbags: made-up
content, labelled simulated in the test names) -> contract topics, with remapping, a
list of what cannot be used, and a clear refusal for a bag with nothing usable."""

import numpy as np
import pytest
from morvarid_common import contract
from morvarid_common.framing import with_checksum
from rosbags.rosbag2 import StoragePlugin, Writer

from morvarid_bag import bag as bagmod
from morvarid_ingest import cdr, foreign
from morvarid_report import report


def _write_other_boat(path, storage, with_usable=True):
    store = bagmod.typestore()
    T = store.types
    with Writer(path, version=8 if storage == StoragePlugin.SQLITE3 else 9,
                storage_plugin=storage) as w:  # fmt: skip
        img = w.add_connection("/camera/image_raw", "sensor_msgs/msg/Image", typestore=store)
        if with_usable:
            fix = w.add_connection("/ublox/fix", "sensor_msgs/msg/NavSatFix", typestore=store)
            imu = w.add_connection("/vectornav/imu", "sensor_msgs/msg/Imu", typestore=store)
            nmea = w.add_connection("/nmea_sentence", "std_msgs/msg/String", typestore=store)
        t0 = 1_700_000_000
        for i in range(120):
            ns = (t0 + i) * 1_000_000_000
            stamp = T["builtin_interfaces/msg/Time"](sec=t0 + i, nanosec=0)
            hdr = T["std_msgs/msg/Header"](stamp=stamp, frame_id="gps")
            image = T["sensor_msgs/msg/Image"](header=hdr, height=0, width=0, encoding="mono8",
                                               is_bigendian=0, step=0, data=np.zeros(0, "uint8"))  # fmt: skip
            w.write(img, ns, store.serialize_cdr(image, "sensor_msgs/msg/Image"))
            if not with_usable:
                continue
            lon = -71.0 + 1e-5 * i  # 0.8 m/s East
            st = T["sensor_msgs/msg/NavSatStatus"](status=0, service=1)
            m = T["sensor_msgs/msg/NavSatFix"](header=hdr, status=st, latitude=44.0, longitude=lon,
                                               altitude=0.0, position_covariance=np.ones(9),
                                               position_covariance_type=2)  # fmt: skip
            w.write(fix, ns, store.serialize_cdr(m, "sensor_msgs/msg/NavSatFix"))
            w.write(nmea, ns, cdr.string_cdr(with_checksum(f"GPHDT,{90 + i % 3}.0,T")))
            q = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
            v = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
            im = T["sensor_msgs/msg/Imu"](header=hdr, orientation=q, orientation_covariance=np.zeros(9),
                                          angular_velocity=v, angular_velocity_covariance=np.zeros(9),
                                          linear_acceleration=v, linear_acceleration_covariance=np.zeros(9))  # fmt: skip
            w.write(imu, ns, store.serialize_cdr(im, "sensor_msgs/msg/Imu"))


@pytest.mark.parametrize("storage", [StoragePlugin.SQLITE3, StoragePlugin.MCAP])
def test_other_boats_bag_mapped_to_the_contract(tmp_path, storage):
    src = tmp_path / "other"
    _write_other_boat(src, storage)
    assert foreign.is_bag(src)
    out = tmp_path / "ours"
    s = foreign.convert(src, out, ["/nmea_sentence:=compass/nmea"])
    assert s["mapped"] == {
        "/nmea_sentence": contract.COMPASS_NMEA,
        "/ublox/fix": contract.GNSS_FIX,
        "/vectornav/imu": contract.IMU_DATA,
    }
    assert [u["topic"] for u in s["unusable"]] == ["/camera/image_raw"]
    assert "sensor_msgs/msg/Image" in s["unusable"][0]["why"]
    with bagmod.BagReader(out) as r:
        assert r.custom_data[bagmod.SOURCE_KEY] == "field"
        assert r.counts[r.find(contract.GNSS_FIX)] == 120
        assert r.counts[r.find(contract.COMPASS_NMEA)] == 120
    run = report.load_run(out, min_line_length=50.0)
    assert len(run.lines) == 1 and run.lines[0].label == "W->E"


def test_bag_with_nothing_usable_is_refused_clearly(tmp_path, capsys):
    from morvarid_ingest import ingest

    src = tmp_path / "cam"
    _write_other_boat(src, StoragePlugin.MCAP, with_usable=False)
    with pytest.raises(
        foreign.ForeignBagError, match=r"/camera/image_raw \(sensor_msgs/msg/Image\)"
    ):
        foreign.convert(src, tmp_path / "x")
    assert ingest.main([str(src), "--out", str(tmp_path / "y")]) == 1
    assert "no topic of a type the graph uses" in capsys.readouterr().err
