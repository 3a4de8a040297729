"""Every module of the workspace says what it is in a short docstring (issue 13, part 5).

The reasoning behind a module lives in ``docs/design/<package>.md``; the docstring names
what the module is and which equation or book section it follows.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

pytestmark = pytest.mark.unit

SRC = Path(__file__).resolve().parents[2]
MAX_LINES = 12


def _modules():
    for path in sorted(SRC.glob("*/*/**/*.py")):
        rel = path.relative_to(SRC)
        if rel.parts[1] == "test" or path.name == "setup.py":
            continue
        yield path


def test_the_walk_finds_the_workspace_modules():
    names = {p.relative_to(SRC).as_posix() for p in _modules()}
    assert "morvarid_common/morvarid_common/contract.py" in names
    assert "morvarid_guidance/morvarid_guidance/planner.py" in names
    assert not any("/test/" in n for n in names)


def test_module_docstrings_are_short_and_point_to_the_design_notes():
    long, missing, dangling = [], [], []
    root = SRC.parent
    for path in _modules():
        doc = ast.get_docstring(ast.parse(path.read_text()))
        rel = path.relative_to(SRC).as_posix()
        if path.name != "__init__.py" and not doc:
            missing.append(rel)
            continue
        if doc and len(doc.strip().splitlines()) > MAX_LINES:
            long.append(f"{rel} ({len(doc.strip().splitlines())} lines)")
        for line in (doc or "").splitlines():
            if line.startswith("Design notes: ``"):
                target = line.split("``")[1]
                if not (root / target).is_file():
                    dangling.append(f"{rel} -> {target}")
    assert not missing, f"modules without a docstring: {missing}"
    assert not long, f"module docstrings over {MAX_LINES} lines: {long}"
    assert not dangling, f"design notes that do not exist: {dangling}"
