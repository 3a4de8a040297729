"""core: the diagnostics status levels, rates and the sentence-type preference."""

from __future__ import annotations

import morvarid_drivers.compass as compass
from morvarid_common.diagnostics import ERROR, OK, WARN
from morvarid_drivers.core import DriverCore, PortState, Preference, link_status
from morvarid_drivers.framing import with_checksum

CFG = compass.CompassConfig()  # stale 0.5 s, lost 3.0 s
HDT = (with_checksum("HCHDT,10.0,T") + "\r\n").encode()
NO_HEADING = (with_checksum("HCHDT,,T") + "\r\n").encode()


def status(core, now, connected=True, **kw):
    return link_status("compass", core, PortState("/dev/x", connected, **kw), now, CFG)


def make():
    core = DriverCore(compass.CompassMapper(CFG), compass.SUPPORTED, CFG)
    core.stats.first_t = 0.0
    return core


def test_levels_follow_the_data():
    core = make()
    assert status(core, 0.1).level == OK  # starting
    assert status(core, 1.0).level == WARN  # nothing yet
    assert "lost" in status(core, 4.0).message and status(core, 4.0).level == ERROR
    for k in range(10):
        core.feed(HDT, 4.0 + 0.1 * k)
    st = status(core, 5.0)
    assert st.level == OK and st.values["good_HDT"] == 10
    assert status(core, 5.5).level == WARN and "stale" in status(core, 5.6).message
    assert status(core, 9.0).level == ERROR
    core.feed(NO_HEADING, 9.0)  # sentences flow but carry no data
    st = status(core, 9.1)
    assert st.level == WARN and "without data" in st.message and st.values["no_data_HDT"] == 1


def test_port_not_open_is_an_error_with_the_reason():
    st = status(make(), 0.1, connected=False, last_error="FileNotFoundError: x", retry_in=2.0)
    assert st.level == ERROR and "FileNotFoundError" in st.message and "2.0 s" in st.message


def test_rates_and_counts_per_reason():
    core = make()
    status(core, 0.0)
    bad = HDT.replace(b"10.0", b"11.0")
    for k in range(20):
        core.feed(HDT + bad, 0.05 * k)
    st = status(core, 1.0)
    assert st.values["rate_HDT_hz"] == "20.00"
    assert st.values["rejected_bad_checksum"] == 20
    assert "bad_checksum" in st.values["last_error"]
    assert all(f"rejected_{r}" in st.values for r in ("unparsable", "too_long", "stale"))


def test_preference():
    p = Preference(("A", "B", "C"), timeout=1.0)
    assert p.use("C", 0.0) and p.use("B", 0.1) and not p.use("C", 0.2)
    assert p.use("A", 0.3) and not p.use("B", 0.4)
    assert p.use("B", 1.5)  # A not seen for more than 1 s
    forced = Preference(("A", "B"), 1.0, "b")
    assert not forced.use("A", 0.0) and forced.use("B", 0.0)


def test_tag_block_times_stamp_the_outputs_with_stamp_source_tag():
    from dataclasses import replace

    from morvarid_common.framing import tag_block

    tagged = (tag_block(time=12.34) + with_checksum("HCHDT,10.0,T") + "\r\n").encode()
    data = tagged + HDT  # the second sentence has no TAG block: stamped on receipt
    by_receipt = DriverCore(compass.CompassMapper(CFG), compass.SUPPORTED, CFG)
    _, out = by_receipt.feed_stamped(data, 20.0)
    assert [t for _, t in out] == [20.0, 20.0] and by_receipt.stats.tag_stamped == 0
    cfg = replace(CFG, stamp_source="tag")
    by_tag = DriverCore(compass.CompassMapper(cfg), compass.SUPPORTED, cfg)
    frames, out = by_tag.feed_stamped(data, 20.0)
    assert len(frames) == 2 and [t for _, t in out] == [12.34, 20.0]
    assert by_tag.stats.tag_stamped == 1
    bad = tag_block(time=5.0).replace("*", "*0") + with_checksum("HCHDT,10.0,T") + "\r\n"
    _, out = by_tag.feed_stamped(bad.encode(), 30.0)  # a TAG block failing its checksum
    assert [t for _, t in out] == [30.0]
    # feed() keeps its shape for the replay's re-parser
    assert by_tag.feed(tagged, 40.0)[1] and by_tag.stats.tag_stamped == 2


def test_stamp_source_is_checked():
    from dataclasses import replace

    import pytest

    with pytest.raises(ValueError, match="stamp_source"):
        replace(CFG, stamp_source="gps").validate()
