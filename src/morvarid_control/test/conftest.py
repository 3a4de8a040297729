"""Fixtures shared by the shore link's tests."""

from __future__ import annotations

import pytest
from morvarid_control.server import ServerLimits, ShoreServer


@pytest.fixture
def server_factory(request):
    """Start ShoreServers on free ports (the test module's SECRET unless given); stop them."""
    servers = []

    def make(secret=..., **limits):
        if secret is ...:
            secret = request.module.SECRET
        s = ShoreServer(ServerLimits(**limits), secret, "no secret for this test")
        s.start("127.0.0.1", 0)
        servers.append(s)
        return s

    yield make
    for s in servers:
        s.stop()
