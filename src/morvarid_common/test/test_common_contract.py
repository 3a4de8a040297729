"""The topic contract: one module holds every topic name; docs/interfaces.md follows it."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
from morvarid_common import contract

REPO = Path(__file__).resolve().parents[3]
SRC = REPO / "src"
DOC = REPO / "docs" / "interfaces.md"
CREATE = {"create_publisher", "create_subscription", "create_service", "create_client"}


def _sources():
    for p in sorted(SRC.glob("*/morvarid_*/**/*.py")):
        if p.name != "contract.py" or p.parent.name != "morvarid_common":
            yield p


def _topic_literals(tree: ast.AST):
    """(line, text) of string constants that name a contract topic.

    A constant equal to a topic name with a "/" in it (or its absolute form) counts
    anywhere; a one-word name (``battery``, ``clock``) counts where it is the topic
    argument of a ``create_publisher``-like call, the only place such a word is
    unambiguously a topic. An f-string as that argument counts too.
    """
    multi = {n for n in contract.BY_NAME if "/" in n} | {contract.EKF_RESET}
    multi |= {"/" + n for n in multi}
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            if node.value in multi:
                yield node.lineno, node.value
        elif isinstance(node, ast.Call):
            fn = node.func
            name = fn.attr if isinstance(fn, ast.Attribute) else getattr(fn, "id", "")
            if name not in CREATE or len(node.args) < 2:
                continue
            arg = node.args[1]
            if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                yield arg.lineno, arg.value
            elif isinstance(arg, ast.JoinedStr):
                yield arg.lineno, ast.unparse(arg)


def test_no_topic_name_outside_the_contract():
    found = []
    for p in _sources():
        for line, text in _topic_literals(ast.parse(p.read_text(), str(p))):
            found.append(f"{p.relative_to(REPO)}:{line}: {text!r}")
    assert not found, "topic names outside morvarid_common.contract:\n" + "\n".join(found)


def test_the_scan_sees_what_it_looks_for():
    code = (
        'a = "gnss/fix"\nb = "/odometry/filtered"\n'
        'node.create_publisher(T, "battery", 10)\nnode.create_subscription(T, f"cmd/{s}", cb, 1)\n'
        'c = "battery"\n'  # a one-word name outside a create call is a word, not a topic
    )
    hits = [text for _, text in _topic_literals(ast.parse(code))]
    assert hits == ["gnss/fix", "/odometry/filtered", "battery", "f'cmd/{s}'"]


def test_table_is_well_formed():
    assert len(contract.BY_NAME) == len(contract.TOPICS)
    for t in contract.TOPICS:
        assert t.qos in contract.QOS_CLASSES, t
        assert t.type.count("/msg/") == 1, t
        assert not t.name.startswith("/"), t
        assert t.depth >= 1
    assert contract.topic("/gnss/fix").qos == contract.SENSOR
    assert contract.topic("mission/plan").latched
    with pytest.raises(KeyError):
        contract.topic("no/such/topic")
    assert contract.sonar_depth("port") in contract.BY_NAME
    assert all(contract.cmd(s) in contract.BY_NAME for s in contract.CMD_SOURCES)
    assert all(contract.cmd_thrust(s) in contract.BY_NAME for s in contract.CMD_THRUST_SOURCES)


def test_doc_table_is_generated_from_the_module():
    text = DOC.read_text()
    assert contract.render_doc(text) == text, (
        "docs/interfaces.md's topic table differs from morvarid_common.contract: run "
        "`.venv/bin/python -m morvarid_common.contract --write docs/interfaces.md`"
    )


def test_render_doc_replaces_only_the_table():
    doc = f"head\n{contract.TABLE_BEGIN}\nold\n{contract.TABLE_END}\ntail\n"
    out = contract.render_doc(doc)
    assert out.startswith("head\n") and out.endswith("\ntail\n")
    assert "old" not in out and "| gnss/fix |" in out
    with pytest.raises(ValueError):
        contract.render_doc("no table here")


def test_qos_profiles_follow_the_classes():
    from morvarid_common import qos
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    assert qos.profile("mission/path") is qos.LATCHED
    assert qos.LATCHED.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert qos.profile("gnss/fix").reliability == ReliabilityPolicy.BEST_EFFORT
    assert qos.profile("gnss/nmea").depth == 100
    assert qos.profile("control/request") is qos.reliable(20)
