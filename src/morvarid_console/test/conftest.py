"""Fixtures of the console's tests: a secret file, a fake boat, a console process."""

from __future__ import annotations

import os

import pytest
from morvarid_console.testing import ConsoleProcess, FakeBoat

SECRET = b"console-test-secret-0123456789"


@pytest.fixture
def secret_file(tmp_path):
    path = tmp_path / "shore.secret"
    path.write_bytes(SECRET + b"\n")
    os.chmod(path, 0o600)
    return path


@pytest.fixture
def fake_boat():
    boats = []

    def make(**kw):
        b = FakeBoat(SECRET, **kw)
        boats.append(b)
        return b

    yield make
    for b in boats:
        b.stop()


@pytest.fixture
def console(tmp_path):
    procs = []

    def start(*args):
        c = ConsoleProcess(*args, log=tmp_path / f"console{len(procs)}.log")
        procs.append(c)
        return c

    yield start
    for c in procs:
        c.stop()
