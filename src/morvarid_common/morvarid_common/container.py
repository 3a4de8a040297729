"""``morvarid_container``: several nodes in one process and one executor (composition).

Design notes: ``docs/design/common.md``, section ``morvarid_common.container``.
"""

from __future__ import annotations

import json
import sys
from importlib.metadata import entry_points
from pathlib import Path

GROUP = "morvarid_components"


def find_component(package: str, executable: str):
    """The node class registered as ``executable`` by ``package``."""
    for ep in entry_points(group=GROUP):
        if ep.name == executable and ep.value.split(".")[0] == package:
            return ep.load()
    raise ValueError(
        f"no node {executable!r} of package {package} in the {GROUP!r} entry points "
        "(is the package installed?)"
    )


def load_spec(path: str | Path) -> dict:
    spec = json.loads(Path(path).read_text())
    nodes = spec.get("nodes")
    if not isinstance(nodes, list) or not nodes:
        raise ValueError(f"{path}: 'nodes' must be a non-empty list")
    for n in nodes:
        missing = {"name", "package", "executable", "ros_args"} - set(n)
        if missing:
            raise ValueError(f"{path}: node entry {n!r} lacks {sorted(missing)}")
    return spec


def main(args=None) -> int:
    from .runner import run_nodes

    argv = sys.argv[1:] if args is None else list(args)
    if len(argv) != 1:
        print("usage: morvarid_container SPEC.json", file=sys.stderr)
        return 2
    try:
        spec = load_spec(argv[0])
        classes = [(n, find_component(n["package"], n["executable"])) for n in spec["nodes"]]
    except (OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr, flush=True)
        return 1
    exit_file = spec.get("exit_file")

    def factory(entry, cls):
        return lambda: cls(cli_args=list(entry["ros_args"]))

    policy = {n["name"]: n.get("on_exit", "fail") for n in spec["nodes"]}

    def on_done(name: str, code: int) -> bool:
        where = f"[container {spec.get('name', '')}] node {name} finished (exit {code})"
        if policy[name] == "ignore":  # as a process of its own: the others go on
            print(f"{where}; the other nodes go on", flush=True)
            return False
        print(where, flush=True)
        if exit_file:
            Path(exit_file).write_text(json.dumps({"node": name, "code": code}))
        return True

    factories = [(entry["name"], factory(entry, cls)) for entry, cls in classes]
    return run_nodes(factories, args=[sys.argv[0]], on_done=on_done)


if __name__ == "__main__":
    raise SystemExit(main())
