"""docs/equations.md: every function, test, node and parameter it names exists."""

from __future__ import annotations

import ast
import dataclasses
import importlib
import re
from functools import cache
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
DOC = REPO / "docs" / "equations.md"
EQUATIONS = ("2", "4", "5", "6", "7", "8", "9", "10", "11", "12", "13", "14", "15")


def _rows():
    rows = []
    for line in DOC.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 6 and cells[0] not in ("eq", "---"):
            rows.append(cells)
    return rows


def _ticks(cell: str) -> list[str]:
    return re.findall(r"`([^`]+)`", cell)


def _resolve(ref: str):
    mod, _, attr = ref.partition(":")
    obj = importlib.import_module(mod)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj


@cache
def _test_names(path: str) -> frozenset:
    tree = ast.parse((REPO / path).read_text())
    return frozenset(n.name for n in tree.body if isinstance(n, ast.FunctionDef))


def _covered(eq_cell: str) -> set[str]:
    m = re.match(r"(\d+)(?:-(\d+))?", eq_cell)
    lo, hi = int(m.group(1)), int(m.group(2) or m.group(1))
    return {str(i) for i in range(lo, hi + 1)}


def test_every_equation_has_a_row():
    rows = _rows()
    assert rows, "no table rows found in docs/equations.md"
    covered = set().union(*(_covered(r[0]) for r in rows))
    assert covered >= set(EQUATIONS), sorted(set(EQUATIONS) - covered)


@pytest.mark.parametrize("row", _rows(), ids=lambda r: f"eq{r[0]}")
def test_the_names_of_a_row_exist(row):
    _, _, function, test, node, params = row
    (ref,) = _ticks(function)
    assert callable(_resolve(ref)), ref
    for t in _ticks(test):
        path, _, name = t.partition("::")
        assert name in _test_names(path), t
    for mod in _ticks(node):
        importlib.import_module(mod)
    for ref in _ticks(params):
        cls_ref, _, field = ref.rpartition(".")
        cls = _resolve(cls_ref)
        assert field in {f.name for f in dataclasses.fields(cls)}, ref


def test_the_helpers_named_below_the_table_exist():
    text = DOC.read_text().split("Helpers with one home each", 1)[1]
    refs = _ticks(text)
    assert len(refs) >= 8
    for ref in refs:
        _resolve(ref)


# The helpers of "one home each": no other module of src defines or imports them.
_HOMES = {
    "wrap": "morvarid_common/angles.py",
    "yaw_from_quaternion": "morvarid_common/angles.py",
    "roll_pitch_from_quaternion": "morvarid_common/angles.py",
    "quaternion_from_yaw": "morvarid_common/angles.py",
    "pymap3d": "morvarid_common/geodesy.py",
}


def _product_modules():
    for p in sorted((REPO / "src").glob("*/*/**/*.py")):
        if "/test/" not in p.as_posix() and ".venv" not in p.parts:
            yield p


def test_angle_and_geodesy_helpers_have_one_home():
    stray = []
    for p in _product_modules():
        rel = p.relative_to(REPO / "src").as_posix().split("/", 1)[1]
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.FunctionDef):
                name = node.name.lstrip("_")
                key = "wrap" if name in ("wrap", "wrap_angle", "wrap_pi") else name
                if key in _HOMES and _HOMES[key] != rel:
                    stray.append(f"{rel}: def {node.name}")
            elif isinstance(node, (ast.Import, ast.ImportFrom)):
                mods = (
                    [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module]
                )
                if "pymap3d" in mods and rel != _HOMES["pymap3d"]:
                    stray.append(f"{rel}: imports pymap3d")
            elif isinstance(node, ast.Constant) and node.value == 36.856451:
                if rel != "morvarid_common/contract.py":
                    stray.append(f"{rel}: the default datum as a literal")
    assert stray == []
