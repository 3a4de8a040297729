"""cdr.ros_to_cdr (the ingest's direct CDR packing) is rosbags' serialize_cdr byte for
byte: on every parsed message of the real logs (data/field/*/SOURCE.md), and on
made-up values of every message type the ingest writes (NaN, extremes, long strings)."""

from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from morvarid_ingest import cdr, ingest

FIELD = Path(__file__).parent / "data" / "field"


def test_direct_cdr_equals_rosbags_on_the_real_logs(tmp_path, monkeypatch):
    seen = {}
    real = cdr.ros_to_cdr

    def checked(msg, msgtype=None):
        msgtype = cdr._msgtype_of(msg)
        out = real(msg)
        assert out == cdr.ros_to_cdr_typestore(msg, msgtype), msgtype
        seen[msgtype] = seen.get(msgtype, 0) + 1
        return out

    monkeypatch.setattr(cdr, "ros_to_cdr", checked)
    for i, log in enumerate(("gpsd/humminbird-M37.log", "gpsd/pypilot.log",
                             "signalk/n2kd-183-merrimac.log")):  # fmt: skip
        ing = ingest.Ingest(tmp_path / f"b{i}", fast_parse=False)  # the ROS messages path
        ing.add_file(FIELD / log)
        ing.close()
    assert {"sensor_msgs/msg/NavSatFix", "geometry_msgs/msg/TwistWithCovarianceStamped",
            "sensor_msgs/msg/Imu", "sensor_msgs/msg/Range"} <= set(seen)  # fmt: skip


floats = st.floats(allow_nan=True, allow_infinity=True, width=64)


@settings(max_examples=40, deadline=None)
@given(floats, floats, st.integers(-(2**31), 2**31 - 1), st.integers(0, 2**32 - 1),
       st.text(max_size=40), st.lists(floats, min_size=36, max_size=36),
       st.integers(0, 255), st.integers(-128, 127))  # fmt: skip
def test_direct_cdr_equals_rosbags_on_made_up_messages(a, b, sec, nsec, text, cov, u8, i8):
    from geometry_msgs.msg import TwistWithCovarianceStamped
    from sensor_msgs.msg import Imu, NavSatFix, Range, Temperature, TimeReference

    f32 = float(np.float32(a)) if abs(a) < 3e38 or a != a else 0.0  # Range's float32
    msgs = []
    m = NavSatFix()
    m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id = sec, nsec, text
    m.status.status, m.status.service = i8, u8
    m.latitude, m.longitude, m.altitude = a, b, a
    m.position_covariance, m.position_covariance_type = cov[:9], u8
    msgs.append(m)
    m = TwistWithCovarianceStamped()
    m.header.frame_id = text
    m.twist.twist.linear.x, m.twist.twist.angular.z = a, b
    m.twist.covariance = cov
    msgs.append(m)
    m = Imu()
    m.orientation.z, m.orientation_covariance = a, cov[9:18]
    m.linear_acceleration_covariance = cov[18:27]
    msgs.append(m)
    m = Range()
    m.header.frame_id, m.radiation_type, m.range, m.field_of_view = text, u8, f32, f32
    msgs.append(m)
    m = Temperature()
    m.temperature, m.variance = a, b
    msgs.append(m)
    m = TimeReference()
    m.time_ref.sec, m.source = sec, text
    msgs.append(m)
    for m in msgs:
        assert cdr.ros_to_cdr(m) == cdr.ros_to_cdr_typestore(m, cdr._msgtype_of(m))


def test_feed_sentence_is_feed_on_the_real_logs(tmp_path, monkeypatch):
    """The ingest's re-parse of its checked sentences (Reparser.feed_sentence: no second
    framing) gives the bag and the summary that Reparser.feed gives."""
    from morvarid_bag.replay import Reparser

    from morvarid_bag import bag as bagmod

    def run(name, log):
        ing = ingest.Ingest(tmp_path / name)
        ing.add_file(FIELD / log)
        summ = ing.close()
        summ.pop("inputs")
        with bagmod.BagReader(tmp_path / name) as r:
            return summ, [(t, n, bytes(raw)) for t, n, raw in r.messages()]

    for i, log in enumerate(("gpsd/humminbird-M37.log", "gpsd/pypilot.log",
                             "signalk/n2kd-183-merrimac.log")):  # fmt: skip
        fast = run(f"f{i}", log)
        with monkeypatch.context() as m:
            m.setattr(Reparser, "feed_sentence", Reparser.feed)
            slow = run(f"s{i}", log)
        assert fast == slow, log
        assert fast[0]["drivers"]
