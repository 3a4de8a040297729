"""Launch profiles: which nodes a run starts, with which parameters (pure, no rclpy).

A profile is a YAML file in ``morvarid_bringup/profiles/`` (sim, boat, replay): nodes
with package, executable, parameter files, overrides (``set``), remappings, ``on_exit``
(fail | shutdown | ignore | restart) and ``wait``; optional namespace, use_sim_time,
container, arguments and options (``--speedup``...). ``load_profile``,
``apply_overrides`` (``--set``, ``--remap``, ``--without``, ``--only``) and
``node_parameters`` are what the launcher uses. The format in full, with every key:
docs/design/bringup.md (profiles.py).
"""

from __future__ import annotations

import copy
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

ON_EXIT = ("fail", "shutdown", "ignore", "restart")
_SUBST = re.compile(r"\$\((\w+)(?:\s+([^)\s]+))?(?:\s+([^)]*))?\)")


class ProfileError(ValueError):
    """A profile or an override that cannot be used, with the reason."""


@dataclass
class NodeSpec:
    name: str
    package: str
    executable: str
    parameters: list[str] = field(default_factory=list)
    set: dict[str, Any] = field(default_factory=dict)
    remappings: dict[str, str] = field(default_factory=dict)
    on_exit: str = "fail"
    wait: bool = True
    args: list[str] = field(default_factory=list)
    container: str | None = None  # None: the profile's ``container``; "": its own process
    max_restarts: int = 5  # on_exit restart: restarts before a death ends the run
    restart_delay: float = 0.5  # on_exit restart: s before a restart (doubled, see above)
    optional: bool = False  # started only when an option ``enables`` it (--foxglove)


@dataclass
class OptionSpec:
    """A profile's own command-line option (``--speedup 10``) and the parameters it sets.

    ``set`` lists ``node.param`` targets. With ``split`` the value is split on that
    separator and the parts go to the targets in order (``--current 0.1,-0.2``);
    without, the value goes to every target.
    ``type`` is float, int or str; ``choices`` limits the values. ``enables`` names an
    optional node that the option starts; with ``const`` the option may be given without
    a value (``--foxglove`` = ``--foxglove 8765``).
    """

    name: str
    set: list[str]
    help: str = ""
    type: str = "str"
    split: str = ""
    choices: list[str] = field(default_factory=list)
    enables: str = ""
    const: str | None = None

    def to_sets(self, value: str) -> list[str]:
        # without a separator the one value goes to every target (--seed sets both seeds)
        parts = value.split(self.split) if self.split else [value] * len(self.set)
        if len(parts) != len(self.set):
            raise ProfileError(
                f"--{self.name} {value!r}: expected {len(self.set)} value(s) separated by "
                f"{self.split!r}"
            )
        conv = {"float": float, "int": int, "str": str}[self.type]
        out = []
        for target, part in zip(self.set, parts, strict=True):
            part = part.strip()
            try:
                conv(part)
            except ValueError as exc:
                raise ProfileError(
                    f"--{self.name} {value!r}: {part!r} is not a {self.type}"
                ) from exc
            if self.choices and part not in self.choices:
                raise ProfileError(f"--{self.name} {part!r}: choose from {self.choices}")
            out.append(f"{target}={part}")
        return out


@dataclass
class Profile:
    name: str
    description: str = ""
    namespace: str = ""
    use_sim_time: bool = False
    nodes: dict[str, NodeSpec] = field(default_factory=dict)
    source: str = ""
    options: dict[str, OptionSpec] = field(default_factory=dict)
    arguments: list[str] = field(default_factory=list)
    container: str = ""  # default process group of the nodes ("" = one process each)
    optional: dict[str, NodeSpec] = field(default_factory=dict)  # not started unless enabled

    def container_of(self, node: str) -> str:
        """The container a node runs in ("" = a process of its own)."""
        c = self.nodes[node].container
        return self.container if c is None else c

    def groups(self) -> dict[str, list[str]]:
        """Process name -> its nodes, in profile order: a container's name or, for a
        node in a process of its own, the node's name."""
        out: dict[str, list[str]] = {}
        for name in self.nodes:
            out.setdefault(self.container_of(name) or name, []).append(name)
        return out

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "description": self.description,
            "namespace": self.namespace,
            "use_sim_time": self.use_sim_time,
            "container": self.container,
            "nodes": {
                n.name: {
                    "package": n.package,
                    "executable": n.executable,
                    "parameters": list(n.parameters),
                    "set": dict(n.set),
                    "remappings": dict(n.remappings),
                    "on_exit": n.on_exit,
                    "wait": n.wait,
                    "args": list(n.args),
                    **({} if n.container is None else {"container": n.container}),
                    **(
                        {"max_restarts": n.max_restarts, "restart_delay": n.restart_delay}
                        if n.on_exit == "restart"
                        else {}
                    ),
                    **({"optional": True} if n.optional else {}),
                }
                for n in [*self.nodes.values(), *self.optional.values()]
            },
        }


def profiles_dir() -> Path:
    from morvarid_common.paths import share_dir

    return share_dir("morvarid_bringup") / "profiles"


def find_profile(name_or_path: str) -> Path:
    """A profile by name (``sim``) from the package, or by file path."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") and p.exists():
        return p
    candidate = profiles_dir() / f"{name_or_path}.yaml"
    if candidate.exists():
        return candidate
    known = sorted(x.stem for x in profiles_dir().glob("*.yaml"))
    raise ProfileError(f"no profile {name_or_path!r} (known: {', '.join(known)})")


def parse_profile(data: Any, source: str = "") -> Profile:
    if not isinstance(data, dict):
        raise ProfileError(f"{source}: a profile is a YAML mapping")
    nodes_in = data.get("nodes")
    if not isinstance(nodes_in, dict) or not nodes_in:
        raise ProfileError(f"{source}: 'nodes' must be a non-empty mapping of node name -> spec")
    nodes: dict[str, NodeSpec] = {}
    for name, spec in nodes_in.items():
        if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", str(name)):
            raise ProfileError(f"{source}: node name {name!r} is not a valid ROS node name")
        if not isinstance(spec, dict):
            raise ProfileError(f"{source}: node {name}: spec must be a mapping")
        unknown = set(spec) - {f for f in NodeSpec.__dataclass_fields__ if f != "name"}
        if unknown:
            raise ProfileError(f"{source}: node {name}: unknown keys {sorted(unknown)}")
        for key in ("package", "executable"):
            if not spec.get(key):
                raise ProfileError(f"{source}: node {name}: '{key}' is required")
        on_exit = spec.get("on_exit", "fail")
        if on_exit not in ON_EXIT:
            raise ProfileError(f"{source}: node {name}: on_exit must be one of {ON_EXIT}")
        try:
            max_restarts = int(spec.get("max_restarts", 5))
            restart_delay = float(spec.get("restart_delay", 0.5))
        except (TypeError, ValueError) as exc:
            raise ProfileError(f"{source}: node {name}: max_restarts/restart_delay: {exc}") from exc
        if max_restarts < 0 or restart_delay < 0:
            raise ProfileError(f"{source}: node {name}: max_restarts and restart_delay >= 0")
        nodes[name] = NodeSpec(
            name=name,
            package=str(spec["package"]),
            executable=str(spec["executable"]),
            parameters=[str(x) for x in spec.get("parameters") or []],
            set=dict(spec.get("set") or {}),
            remappings={str(k): str(v) for k, v in (spec.get("remappings") or {}).items()},
            on_exit=on_exit,
            wait=bool(spec.get("wait", True)),
            args=[str(x) for x in spec.get("args") or []],
            container=None if spec.get("container") is None else str(spec["container"]),
            max_restarts=max_restarts,
            restart_delay=restart_delay,
            optional=bool(spec.get("optional", False)),
        )
    optional = {n: spec for n, spec in nodes.items() if spec.optional}
    nodes = {n: spec for n, spec in nodes.items() if not spec.optional}
    if not nodes:
        raise ProfileError(f"{source}: every node is optional")
    options: dict[str, OptionSpec] = {}
    for oname, ospec in (data.get("options") or {}).items():
        if not isinstance(ospec, dict) or not ospec.get("set"):
            raise ProfileError(f"{source}: option {oname}: needs a 'set' list of node.param")
        targets = [str(t) for t in ospec["set"]]
        for t in targets:
            node, _, param = t.partition(".")
            if (node not in nodes and node not in optional) or not param:
                raise ProfileError(f"{source}: option {oname}: {t!r} is not NODE.PARAM of a node")
        enables = str(ospec.get("enables", "") or "")
        if enables and enables not in optional:
            raise ProfileError(
                f"{source}: option {oname}: enables {enables!r}, not an optional node"
            )
        for t in targets:
            if t.partition(".")[0] in optional and t.partition(".")[0] != enables:
                raise ProfileError(f"{source}: option {oname}: sets {t!r} of an optional node "
                                   "it does not enable")  # fmt: skip
        if ospec.get("type", "str") not in ("str", "float", "int"):
            raise ProfileError(f"{source}: option {oname}: type must be str, float or int")
        options[str(oname)] = OptionSpec(
            name=str(oname),
            set=targets,
            help=str(ospec.get("help", "")),
            type=str(ospec.get("type", "str")),
            split=str(ospec.get("split", "")),
            choices=[str(c) for c in ospec.get("choices") or []],
            enables=enables,
            const=None if ospec.get("const") is None else str(ospec["const"]),
        )
    arguments = [str(a) for a in data.get("arguments") or []]
    container = str(data.get("container", "") or "")
    names = {c for c in [container] + [n.container or "" for n in nodes.values()] if c}
    for c in names:
        if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", c):
            raise ProfileError(f"{source}: container name {c!r}: letters, digits and _ only")
        if c in nodes:
            raise ProfileError(f"{source}: container {c!r} has the name of a node")
    return Profile(
        container=container,
        arguments=arguments,
        options=options,
        name=str(data.get("name", Path(source).stem if source else "profile")),
        description=str(data.get("description", "")),
        namespace=str(data.get("namespace", "") or ""),
        use_sim_time=bool(data.get("use_sim_time", False)),
        nodes=nodes,
        optional=optional,
        source=source,
    )


def load_profile(name_or_path: str) -> Profile:
    path = find_profile(name_or_path)
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ProfileError(f"{path}: not valid YAML: {exc}") from exc
    return parse_profile(data, str(path))


def bind_arguments(profile: Profile, values: dict[str, str]) -> Profile:
    """Replace ``$(arg NAME)`` in every node's parameters, overrides and args.

    A profile lists its positional arguments (``arguments: [bag]``), given after the
    profile name: ``morvarid launch replay runs/x/bag``.
    """
    missing = [a for a in profile.arguments if a not in values]
    if missing:
        raise ProfileError(f"profile {profile.name} needs argument(s): {' '.join(missing)}")
    prof = copy.deepcopy(profile)

    def bind(v: Any) -> Any:
        if isinstance(v, dict):
            return {k: bind(x) for k, x in v.items()}
        if isinstance(v, list):
            return [bind(x) for x in v]
        if isinstance(v, str):
            for name, val in values.items():
                v = v.replace(f"$(arg {name})", val)
            if "$(arg " in v:
                raise ProfileError(f"profile {profile.name}: unknown argument in {v!r}")
        return v

    for spec in [*prof.nodes.values(), *prof.optional.values()]:
        spec.set = bind(spec.set)
        spec.parameters = bind(spec.parameters)
        spec.args = bind(spec.args)
    return prof


def _parse_value(text: str) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def apply_overrides(
    profile: Profile,
    sets: list[str] = (),
    remaps: list[str] = (),
    without: list[str] = (),
    only: list[str] = (),
    isolate: bool = False,
    enable: list[str] = (),
) -> Profile:
    """A copy of ``profile`` with command-line overrides applied.

    ``sets``: ``node.param=value`` (value parsed as YAML, so 10 is an int, 1.5 a float,
    [1, 2] a list), or ``*.param=value`` for every node. ``remaps``: ``node:from:=to``.
    ``without``: node names to leave out; ``only``: keep just these nodes.
    ``isolate``: every node in a process of its own (no containers). ``enable``: optional
    nodes to start (added first, so that ``sets`` reach them).
    """
    prof = copy.deepcopy(profile)
    for name in enable:
        if name not in prof.optional:
            raise ProfileError(f"no optional node {name!r} in profile {prof.name}")
        prof.nodes[name] = prof.optional.pop(name)
    if isolate:
        prof.container = ""
        for spec in prof.nodes.values():
            spec.container = ""
    for name in list(without):
        if name not in prof.nodes:
            raise ProfileError(f"--without {name}: no such node in profile {prof.name}")
        del prof.nodes[name]
    if only:
        missing = [n for n in only if n not in prof.nodes]
        if missing:
            raise ProfileError(f"--only: no such node(s) {missing} in profile {prof.name}")
        prof.nodes = {n: s for n, s in prof.nodes.items() if n in only}
    for item in sets:
        key, sep, value = item.partition("=")
        node, dot, param = key.partition(".")
        if not sep or not dot or not param:
            raise ProfileError(f"--set {item!r}: expected NODE.PARAM=VALUE")
        targets = list(prof.nodes) if node == "*" else [node]
        for t in targets:
            if t not in prof.nodes:
                raise ProfileError(f"--set {item!r}: no node {t!r} in profile {prof.name}")
            prof.nodes[t].set[param] = _parse_value(value)
    for item in remaps:
        node, sep, rule = item.partition(":")
        src, sep2, dst = rule.partition(":=")
        if not sep or not sep2 or not src or not dst:
            raise ProfileError(f"--remap {item!r}: expected NODE:FROM:=TO")
        if node not in prof.nodes:
            raise ProfileError(f"--remap {item!r}: no node {node!r} in profile {prof.name}")
        prof.nodes[node].remappings[src] = dst
    return prof


def substitute(value: Any, run_dir: Path) -> Any:
    """Resolve ``$(run_dir)``, ``$(env NAME [default])``, ``$(share pkg)`` recursively."""
    if isinstance(value, dict):
        return {k: substitute(v, run_dir) for k, v in value.items()}
    if isinstance(value, list):
        return [substitute(v, run_dir) for v in value]
    if not isinstance(value, str):
        return value

    def repl(m: re.Match) -> str:
        kind, arg, default = m.group(1), m.group(2), m.group(3)
        if kind == "run_dir":
            return str(run_dir)
        if kind == "env":
            if arg is None:
                raise ProfileError("$(env NAME) needs a variable name")
            if arg in os.environ:
                return os.environ[arg]
            if default is not None:
                return default
            raise ProfileError(f"$(env {arg}): variable not set and no default given")
        if kind == "share":
            from morvarid_common.paths import share_dir

            return str(share_dir(arg))
        raise ProfileError(f"unknown substitution $({kind} ...)")

    out = _SUBST.sub(repl, value)
    # keep numbers numbers when the whole string was a substitution of one
    return out


def resolve_parameter_file(ref: str) -> Path:
    """``package/relative/path.yaml`` in that package's share dir, or a plain path."""
    p = Path(ref)
    if p.is_absolute() or p.exists():
        return p
    package, _, rel = ref.partition("/")
    from morvarid_common.paths import share_dir

    path = share_dir(package) / rel
    if not path.exists():
        raise ProfileError(f"parameter file {ref!r} not found ({path})")
    return path


def node_parameters(spec: NodeSpec, profile: Profile, run_dir: Path) -> dict[str, Any]:
    """The merged parameters one node gets: its files in order, then its overrides.

    From each file the ``/**`` section, then the node's own section (by name, with or
    without namespace), are taken, as ROS does when several match.
    """
    params: dict[str, Any] = {}
    for ref in spec.parameters:
        path = resolve_parameter_file(substitute(ref, run_dir))
        try:
            data = yaml.safe_load(path.read_text()) or {}
        except yaml.YAMLError as exc:
            raise ProfileError(f"{path}: not valid YAML: {exc}") from exc
        if not isinstance(data, dict):
            raise ProfileError(f"{path}: a parameter file is a mapping of node names")
        keys = ["/**", spec.name, "/" + spec.name]
        if profile.namespace:
            keys.append(profile.namespace.rstrip("/") + "/" + spec.name)
        for key in keys:
            section = data.get(key)
            if isinstance(section, dict) and isinstance(section.get("ros__parameters"), dict):
                params.update(section["ros__parameters"])
    if profile.use_sim_time:
        params["use_sim_time"] = True
    params.update(spec.set)
    return substitute(params, run_dir)
