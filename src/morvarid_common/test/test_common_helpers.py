"""Tests of the shared node helpers: typed parameters, diagnostics, time, domain leases."""

from dataclasses import dataclass

import pytest
from morvarid_common.config import declare_config, param
from morvarid_common.diagnostics import WARN, DiagnosticsTimer, Status
from morvarid_common.testing import DOMAIN_RANGE, NodeTestContext, allocate_domain_id
from morvarid_common.timeutil import fill_stamp, sec_to_stamp_fields, stamp_to_sec
from rclpy.node import Node
from rclpy.parameter import Parameter


@dataclass(frozen=True)
class DemoConfig:
    rate: float = param(20.0, "publish rate, Hz")
    count: int = param(3, "how many")
    name: str = param("x", "a name")
    flag: bool = param(False, "a flag")
    gains: list[float] = param([1.0, 2.0], "gains")
    ports: list[str] = param(["a"], "ports")
    windows: list[float] = param([], "empty by default")

    def validate(self) -> None:
        if self.rate <= 0:
            raise ValueError(f"rate must be > 0, got {self.rate}")


def test_stamp_round_trip():
    assert sec_to_stamp_fields(1.5) == (1, 500_000_000)
    assert sec_to_stamp_fields(-0.25) == (-1, 750_000_000)

    class S:
        sec = 0
        nanosec = 0

    assert stamp_to_sec(fill_stamp(S(), 12.000000001)) == pytest.approx(12.000000001, abs=1e-9)


def test_domain_leases_are_exclusive():
    a = allocate_domain_id()
    b = allocate_domain_id()
    try:
        assert a.domain_id != b.domain_id
        assert a.domain_id in DOMAIN_RANGE and b.domain_id in DOMAIN_RANGE
    finally:
        a.close()
        b.close()


def test_declare_config_defaults_overrides_and_validation():
    with NodeTestContext() as ctx:
        node = Node("demo", context=ctx.context)
        cfg = declare_config(node, DemoConfig)
        assert cfg == DemoConfig()
        desc = node.describe_parameter("rate")
        assert desc.description == "publish rate, Hz"
        node2 = Node(
            "demo2",
            context=ctx.context,
            parameter_overrides=[
                Parameter("rate", value=5),  # an int where a float is declared: coerced
                Parameter("gains", value=[3.0]),
                Parameter("ports", value=["p", "q"]),
                Parameter("windows", value=[30.0, 60.0]),
            ],
        )
        cfg2 = declare_config(node2, DemoConfig)
        assert cfg2.rate == 5.0 and isinstance(cfg2.rate, float)
        assert cfg2.gains == [3.0] and cfg2.ports == ["p", "q"]
        assert cfg.windows == [] and cfg2.windows == [30.0, 60.0]
        node3 = Node(
            "demo3", context=ctx.context, parameter_overrides=[Parameter("rate", value=-1.0)]
        )
        with pytest.raises(ValueError, match="rate must be > 0"):
            declare_config(node3, DemoConfig)
        node4 = Node(
            "demo4", context=ctx.context, parameter_overrides=[Parameter("count", value="three")]
        )
        with pytest.raises(ValueError, match="count"):
            declare_config(node4, DemoConfig)
        for n in (node, node2, node3, node4):
            n.destroy_node()


def test_diagnostics_timer_publishes_status():
    from diagnostic_msgs.msg import DiagnosticArray

    with NodeTestContext() as ctx:
        node = Node("diag_src", context=ctx.context)
        listener = Node("diag_sink", context=ctx.context)
        got = []
        listener.create_subscription(DiagnosticArray, "diagnostics", got.append, 10)
        DiagnosticsTimer(node, lambda: Status(WARN, "stale", {"good": 3}), period=0.05)
        ctx.add(node, listener)
        assert ctx.spin_until(lambda: got, timeout=10.0)
        st = got[0].status[0]
        assert st.level == bytes([WARN]) and st.message == "stale"
        assert st.name == "diag_src" and {kv.key: kv.value for kv in st.values} == {"good": "3"}


def test_tag_blocks_are_written_and_read_by_one_pair():
    from morvarid_common.framing import LineAssembler, parse_tag_block, tag_block, tag_time

    block = tag_block("stbd", time=1234.5)
    assert block.startswith("\\c:1234.500,s:stbd*") and block.endswith("\\")
    (frame,) = LineAssembler().feed((block + "$SDDBT,1.0,f,0.3,M,0.2,F*00\r\n").encode())
    assert parse_tag_block(frame.tag) == {"c": "1234.500", "s": "stbd"}
    assert tag_time(frame.tag) == (1234.5, True)
    assert tag_time("c:1609459200125") == (1609459200.125, True)  # milliseconds
    assert tag_time("s:port*00") == (None, False)  # wrong checksum
    assert parse_tag_block("s:port*00") is None
    assert tag_time(tag_block("port")[1:-1]) == (None, True)  # no time in it
    with pytest.raises(ValueError):
        tag_block()
