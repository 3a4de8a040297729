"""shore_link_node in process: a generated secret and shore.json (the sim profile's way)."""

from __future__ import annotations

import json

from morvarid_common.diagnostics import WARN
from morvarid_common.testing import NodeTestContext
from morvarid_control.shore_client import ShoreClient
from morvarid_control.shore_link_node import ShoreLinkNode
from rclpy.parameter import Parameter

from morvarid_control import protocol as P


def _node(ctx, **params):
    overrides = [Parameter(k, value=v) for k, v in {"port": 0, **params}.items()]
    return ShoreLinkNode(context=ctx.context, parameter_overrides=overrides)


def test_a_generated_secret_is_written_with_the_free_port_and_works(tmp_path, monkeypatch):
    monkeypatch.delenv(P.ENV_SECRET, raising=False)
    info_file = tmp_path / "shore.json"
    with NodeTestContext() as ctx:
        node = _node(ctx, generate_secret=True, info_file=str(info_file))
        ctx.add(node)
        info = json.loads(info_file.read_text())
        assert info["port"] == node.port != 0 and info["address"] == "127.0.0.1"
        assert len(info["secret"]) == 64 and info["secret"].encode() == node.secret
        assert "generated for this run" in info["secret_source"]
        assert (info_file.stat().st_mode & 0o077) == 0
        status = node._diagnostics()
        assert "commands disabled" not in status.message, status.message
        with ctx.spinning(), ShoreClient("127.0.0.1", node.port) as c:
            assert c.hello["commands_enabled"] is True
            c.authenticate(info["secret"].encode())
            ack = c.command("ping", timeout=10)
            assert ack["ok"] and ack["reason"] == "pong"


def test_a_configured_secret_wins_and_is_never_copied_into_the_file(tmp_path, monkeypatch):
    monkeypatch.setenv(P.ENV_SECRET, "configured-secret-0123456789")
    info_file = tmp_path / "shore.json"
    with NodeTestContext() as ctx:
        node = _node(ctx, generate_secret=True, info_file=str(info_file))
        ctx.add(node)
        info = json.loads(info_file.read_text())
        assert node.secret == b"configured-secret-0123456789"
        assert "secret" not in info and "MORVARID_SHORE_SECRET" in info["secret_source"]


def test_without_generate_secret_there_is_still_no_secret(tmp_path, monkeypatch):
    monkeypatch.delenv(P.ENV_SECRET, raising=False)
    with NodeTestContext() as ctx:
        node = _node(ctx)
        ctx.add(node)
        assert node.secret is None  # the boat's default: commands refused, said why
        assert "no shared secret" in node._diagnostics().message


def test_a_memory_warning_does_not_hide_that_commands_are_disabled(monkeypatch):
    monkeypatch.delenv(P.ENV_SECRET, raising=False)
    with NodeTestContext() as ctx:
        node = _node(ctx, max_rss_mb=1.0)  # any test process is above 1 MB
        ctx.add(node)
        status = node._diagnostics()
        assert status.level == WARN
        assert "no shared secret" in status.message and "resident memory" in status.message
