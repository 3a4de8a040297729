"""Layering of the workspace: dependencies point one way, rclpy stays in the adapters.

Plain ast checks over src/<pkg>/<pkg>/ (run-time modules; tests and ``testing``
modules left out), no import:

* packages: the graph of workspace packages each package's modules import has no
  cycle and is contained in what package.xml declares (the declared graph's own cycle
  check is in test_bringup_layout);
* modules: the graph of workspace modules (every import, also those inside functions)
  has no cycle (``replay`` <-> ``player_node`` was one);
* rclpy: only node modules (``*_node.py``), the runner, the container and
  ``morvarid_common.qos`` (the contract's QoS classes as rclpy profiles) import rclpy
  at module level, and a module that imports one of those at module level is one of
  them: every other module can be imported without rclpy.
"""

from __future__ import annotations

import ast
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2]
PACKAGES = sorted(p.parent.name for p in SRC.glob("*/package.xml"))
RCLPY_ADAPTERS = {"morvarid_common.runner", "morvarid_common.container", "morvarid_common.qos"}


def _module_name(path: Path) -> str:
    rel = path.relative_to(SRC).parts[1:]  # <pkg>/<pkg>/a/b.py -> <pkg>.a.b
    name = ".".join(rel)[: -len(".py")]
    return name.removesuffix(".__init__")


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in sorted((SRC / pkg / pkg).rglob("*.py")):
            if path.stem == "testing" or "testing" in path.parent.parts:
                continue
            out[_module_name(path)] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> list[tuple[str, bool]]:
    """(imported workspace-or-other module, at module level) of one module."""
    tree = ast.parse(path.read_text(), str(path))
    top = set(map(id, tree.body))
    is_pkg = path.name == "__init__.py"
    base = name.split(".") if is_pkg else name.split(".")[:-1]
    found = []
    for node in ast.walk(tree):
        at_top = id(node) in top
        if isinstance(node, ast.Import):
            found += [(a.name, at_top) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parent = base[: len(base) - node.level + 1]
                mod = ".".join(parent + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            found.append((mod, at_top))
            found += [
                (f"{mod}.{a.name}", at_top) for a in node.names if f"{mod}.{a.name}" in MODULES
            ]
    return found


IMPORTS = {name: _imports(name, path) for name, path in MODULES.items()}


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt) :] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def _declared(pkg: str) -> set[str]:
    root = ET.parse(SRC / pkg / "package.xml").getroot()
    tags = ("depend", "exec_depend", "build_depend")
    return {(e.text or "").strip() for t in tags for e in root.findall(t)}


def test_imported_package_graph_is_declared_and_has_no_cycle():
    graph = {pkg: set() for pkg in PACKAGES}
    for name, imports in IMPORTS.items():
        pkg = name.split(".")[0]
        graph[pkg] |= {m.split(".")[0] for m, _ in imports} & set(PACKAGES) - {pkg}
    undeclared = {p: sorted(g - _declared(p)) for p, g in graph.items() if g - _declared(p)}
    assert not undeclared, f"imported but not in package.xml: {undeclared}"
    cycle = _cycle(graph)
    assert cycle is None, "package import cycle: " + " -> ".join(cycle)


def test_the_bag_and_report_packages_sit_below_the_launch_package():
    """rosbag2's split: the bag library knows neither report nor launcher, the report
    no launcher; the launch package is the one that depends on everything."""
    above = {"morvarid_bag": {"morvarid_report", "morvarid_bringup"},
             "morvarid_report": {"morvarid_bringup"}}  # fmt: skip
    for pkg, forbidden in above.items():
        declared = _declared(pkg) & forbidden
        imported = {
            m.split(".")[0]
            for name, imports in IMPORTS.items()
            if name.split(".")[0] == pkg
            for m, _ in imports
        } & forbidden
        assert not declared | imported, f"{pkg} depends on {sorted(declared | imported)}"
    others = set(PACKAGES) - {"morvarid_bringup"}
    assert "morvarid_bringup" not in set().union(*(_declared(p) for p in others))


def test_module_import_graph_has_no_cycle():
    graph = {
        name: {m for m, _ in imports if m in MODULES and m != name}
        for name, imports in IMPORTS.items()
    }
    # a package's __init__ is imported with each of its modules: not an edge of its own
    for name in graph:
        graph[name] = {m for m in graph[name] if not MODULES[m].name == "__init__.py"}
    cycle = _cycle(graph)
    assert cycle is None, "module import cycle: " + " -> ".join(cycle)


def _is_adapter(name: str) -> bool:
    return name.rsplit(".", 1)[-1].endswith("_node") or name in RCLPY_ADAPTERS


@pytest.mark.parametrize("pkg", PACKAGES)
def test_only_nodes_runner_container_and_qos_import_rclpy_at_module_level(pkg):
    problems = []
    for name, imports in IMPORTS.items():
        if name.split(".")[0] != pkg or _is_adapter(name):
            continue
        for mod, at_top in imports:
            if not at_top:
                continue
            if mod.split(".")[0] == "rclpy":
                problems.append(f"{name} imports {mod} at module level")
            elif mod in MODULES and _is_adapter(mod):
                problems.append(f"{name} imports the rclpy adapter {mod} at module level")
    assert not problems, "\n".join(problems)


def test_the_checks_see_the_modules_they_are_about():
    assert {"morvarid_bag.replay", "morvarid_bag.player_node", "morvarid_report.report"} <= set(
        MODULES
    )
    assert ("morvarid_bag.replay", True) in IMPORTS["morvarid_bag.player_node"]
    assert any(m == "rclpy.node" for m, top in IMPORTS["morvarid_bag.recorder_node"] if top)
