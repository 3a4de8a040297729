"""Layout of every src/<package>/: what colcon, rosdep and docker/Dockerfile rely on.

Plain file checks, no ROS import and no build (about a second for all of them):

* package.xml: format 3, name = directory, ament_python, and every dependency is a
  rosdep key verified by hand (test/data/rosdep_keys.yaml, with the rosdistro file each
  was read from), a ROS 2 Jazzy package, or a package of this workspace; no cycles.
* setup.py / setup.cfg: the ament index marker, package.xml, every config/ and
  profiles/ file installed under share/<package>/, console scripts that point at a
  module defining the function, scripts installed under lib/<package>/.
* imports: every third-party import in a package's modules is declared as a run
  dependency (exec_depend or depend) and every one in its tests (test/ and the
  test-support module <pkg>/testing.py) as a run or test dependency; every third-party
  key declared is imported somewhere (true dependencies). ROS and workspace packages
  may be declared without an import (message packages loaded by name, executables).
* profiles: each node's executable is a console script of a declared package and each
  parameter file is installed.
* docker/Dockerfile: built on ros:jazzy-ros-base with rosdep and colcon, pip-installs
  exactly the pip-resolved keys (pinned to requirements.lock), runs `morvarid launch boat`.
"""

from __future__ import annotations

import ast
import configparser
import json
import re
import runpy
import shlex
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import setuptools
import yaml

TEST_DIR = Path(__file__).resolve().parent
SRC = TEST_DIR.parents[1]
REPO = SRC.parent
DOCKERFILE = REPO / "docker" / "Dockerfile"
LOCK = REPO / "requirements.lock"
DATA = yaml.safe_load((TEST_DIR / "data" / "rosdep_keys.yaml").read_text())
KEYS: dict[str, dict] = DATA["rosdep_keys"]
ROS_PACKAGES: dict[str, dict] = DATA["ros_packages"]
NOT_USABLE: dict[str, str] = DATA["not_usable"]
# imports with no rosdep key at all: pip-installed by docker/Dockerfile instead
NO_KEY: dict[str, dict] = DATA.get("no_rosdep_key") or {}
NO_KEY_IMPORTS = {imp for spec in NO_KEY.values() for imp in spec["imports"]}

DEP_TAGS = (
    "depend",
    "build_depend",
    "build_export_depend",
    "buildtool_depend",
    "buildtool_export_depend",
    "exec_depend",
    "test_depend",
    "doc_depend",
)
RUN_TAGS = ("depend", "exec_depend")
STDLIB = set(sys.stdlib_module_names) | {"__future__"}
# The test runner itself: declared by every package, imported by few test files.
RUNNER_KEYS = {"python3-pytest"}

PACKAGES = sorted(p.parent.name for p in SRC.glob("*/package.xml"))
IMPORT_TO_KEY = {imp: key for key, spec in KEYS.items() for imp in spec.get("imports", [])}
PIP_KEYS = {key for key, spec in KEYS.items() if spec["noble"].get("pip")}


def _norm(dist: str) -> str:
    return re.sub(r"[-_.]+", "-", dist).lower()


def read_package_xml(pkg: str) -> ET.Element:
    return ET.parse(SRC / pkg / "package.xml").getroot()


def dependencies(pkg: str) -> dict[str, list[str]]:
    """{tag: [names]} of one package.xml."""
    root = read_package_xml(pkg)
    return {tag: [(e.text or "").strip() for e in root.findall(tag)] for tag in DEP_TAGS}


def setup_kwargs(pkg: str, monkeypatch: pytest.MonkeyPatch) -> dict:
    """The keyword arguments setup.py gives setuptools.setup(), run from its directory."""
    captured: dict = {}
    monkeypatch.chdir(SRC / pkg)
    monkeypatch.setattr(setuptools, "setup", lambda **kw: captured.update(kw))
    runpy.run_path(str(SRC / pkg / "setup.py"), run_name="__main__")
    assert captured, f"{pkg}/setup.py did not call setuptools.setup()"
    return captured


def data_files(kw: dict) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for dest, files in kw.get("data_files", []):
        out.setdefault(dest.rstrip("/"), []).extend(files)
    return out


def console_scripts(kw: dict) -> dict[str, str]:
    out = {}
    for item in kw.get("entry_points", {}).get("console_scripts", []):
        name, _, target = (s.strip() for s in item.partition("="))
        out[name] = target
    return out


def _literal_import_module(node: ast.Call) -> str | None:
    func = node.func
    name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
    if name == "import_module" and node.args and isinstance(node.args[0], ast.Constant):
        value = node.args[0].value
        return value if isinstance(value, str) and not value.startswith(".") else None
    return None


def imported_names(path: Path) -> set[str]:
    """Top-level names of absolute imports (incl. importlib.import_module("literal"))."""
    tree = ast.parse(path.read_text(), str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
        elif isinstance(node, ast.Call):
            mod = _literal_import_module(node)
            if mod:
                names.add(mod.split(".")[0])
    return names


def _is_test_support(path: Path) -> bool:
    return path.stem == "testing" or "testing" in path.parent.parts


def module_files(pkg: str) -> list[Path]:
    """The package's run-time modules (test-support modules ``testing`` excluded)."""
    return [p for p in sorted((SRC / pkg / pkg).rglob("*.py")) if not _is_test_support(p)]


def pkg_test_files(pkg: str) -> list[Path]:
    """Test code: test/ and the package's test-support modules (``<pkg>/testing.py``)."""
    support = [p for p in sorted((SRC / pkg / pkg).rglob("*.py")) if _is_test_support(p)]
    return sorted((SRC / pkg / "test").rglob("*.py")) + support


def required_keys(pkg: str, files: list[Path]) -> tuple[dict[str, set[str]], list[str]]:
    """{dependency name: {files}} the imports of ``files`` need, and unknown imports."""
    need: dict[str, set[str]] = {}
    unknown = []
    for f in files:
        for name in imported_names(f):
            if name in STDLIB or name == pkg or name in NO_KEY_IMPORTS:
                continue
            if name in PACKAGES or name in ROS_PACKAGES:
                key = name
            elif name in IMPORT_TO_KEY:
                key = IMPORT_TO_KEY[name]
            else:
                unknown.append(f"{f.relative_to(SRC)}: import {name}")
                continue
            need.setdefault(key, set()).add(str(f.relative_to(SRC)))
    return need, unknown


def lock_versions() -> dict[str, str]:
    out = {}
    for line in LOCK.read_text().splitlines():
        line = line.split("#")[0].strip()
        if "==" in line:
            name, _, version = line.partition("==")
            out[_norm(name)] = version.strip()
    return out


def dockerfile_instructions() -> list[tuple[str, str]]:
    """(INSTRUCTION, arguments) with continuation lines joined and comments dropped."""
    out: list[tuple[str, str]] = []
    buf = ""
    for raw in DOCKERFILE.read_text().splitlines():
        line = raw.strip()
        if not buf and (not line or line.startswith("#")):
            continue
        if line.startswith("#"):
            continue
        if line.endswith("\\"):
            buf += line[:-1] + " "
            continue
        buf += line
        word, _, rest = buf.partition(" ")
        out.append((word.upper(), rest.strip()))
        buf = ""
    return out


def dockerfile_args() -> dict[str, str]:
    args = {}
    for word, rest in dockerfile_instructions():
        if word == "ARG" and "=" in rest:
            name, _, value = rest.partition("=")
            args[name.strip()] = " ".join(shlex.split(value))
    return args


# --- package.xml -------------------------------------------------------------------------


def test_src_holds_only_packages():
    dirs = sorted(p.name for p in SRC.iterdir() if p.is_dir() and not p.name.startswith((".", "_")))
    assert dirs == PACKAGES, (
        f"directories under src/ without a package.xml: {set(dirs) - set(PACKAGES)}"
    )
    assert len(PACKAGES) >= 7


@pytest.mark.parametrize("pkg", PACKAGES)
def test_package_xml_is_format3_ament_python_named_as_its_directory(pkg):
    root = read_package_xml(pkg)
    assert root.tag == "package" and root.get("format") == "3"
    assert root.findtext("name", "").strip() == pkg
    assert root.findtext("export/build_type", "").strip() == "ament_python"
    for required in ("version", "description", "maintainer", "license"):
        assert root.findtext(required, "").strip(), f"{pkg}/package.xml has no <{required}>"
    assert re.fullmatch(r"\d+\.\d+\.\d+", root.findtext("version").strip())
    assert root.find("maintainer").get("email"), "format 3 needs a maintainer email"


@pytest.mark.parametrize("pkg", PACKAGES)
def test_every_dependency_is_a_verified_key_a_jazzy_package_or_a_workspace_package(pkg):
    deps = dependencies(pkg)
    problems = []
    for tag, names in deps.items():
        if len(names) != len(set(names)):
            problems.append(f"<{tag}> lists a name twice: {sorted(names)}")
        for name in names:
            if name == pkg:
                problems.append(f"<{tag}>{name}</{tag}>: depends on itself")
            elif name in NOT_USABLE:
                problems.append(f"<{tag}>{name}</{tag}>: {NOT_USABLE[name]}")
            elif name not in KEYS and name not in ROS_PACKAGES and name not in PACKAGES:
                problems.append(
                    f"<{tag}>{name}</{tag}>: not a rosdep key verified in "
                    "test/data/rosdep_keys.yaml, a ROS 2 Jazzy package, or a workspace package"
                )
    # <depend> already means build + build_export + exec: repeating it is an error for rosdep
    for name in deps["depend"]:
        for tag in ("build_depend", "build_export_depend", "exec_depend"):
            if name in deps[tag]:
                problems.append(f"{name} is in both <depend> and <{tag}>")
    assert not problems, f"{pkg}/package.xml:\n  " + "\n  ".join(problems)


def test_workspace_dependency_graph_has_no_cycle():
    graph = {
        pkg: sorted({n for names in dependencies(pkg).values() for n in names if n in PACKAGES})
        for pkg in PACKAGES
    }
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in graph[node]:
            if state.get(nxt) == 1:
                cycle = stack[stack.index(nxt) :] + [nxt]
                pytest.fail("dependency cycle: " + " -> ".join(cycle))
            if nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for pkg in PACKAGES:
        if pkg not in state:
            visit(pkg)
    assert graph["morvarid_model"] == [], "morvarid_model is the pure base of the graph"


# --- setup.py / setup.cfg ------------------------------------------------------------------


@pytest.mark.parametrize("pkg", PACKAGES)
def test_setup_py_installs_marker_package_xml_and_data(pkg, monkeypatch):
    kw = setup_kwargs(pkg, monkeypatch)
    root = SRC / pkg
    assert kw["name"] == pkg
    assert pkg in kw["packages"] and (root / pkg / "__init__.py").exists()
    assert not any(p == "test" or p.startswith("test.") for p in kw["packages"])
    files = data_files(kw)
    assert f"resource/{pkg}" in files.get("share/ament_index/resource_index/packages", [])
    assert (root / "resource" / pkg).is_file(), "the ament index marker file is missing"
    assert "package.xml" in files.get(f"share/{pkg}", [])
    for listed in (f for fs in files.values() for f in fs):
        assert (root / listed).is_file(), f"data_files lists {listed}, which does not exist"
    # every file shipped in config/ and profiles/ is installed under share/<pkg>/
    for sub in ("config", "profiles"):
        present = sorted(str(p.relative_to(root)) for p in (root / sub).glob("**/*") if p.is_file())
        installed = sorted(
            f for dest, fs in files.items() if dest.startswith(f"share/{pkg}/{sub}") for f in fs
        )
        assert present == installed, f"{pkg}/{sub}/: on disk {present}, installed {installed}"


@pytest.mark.parametrize("pkg", PACKAGES)
def test_console_scripts_point_at_a_module_defining_the_function(pkg, monkeypatch):
    scripts = console_scripts(setup_kwargs(pkg, monkeypatch))
    for name, target in scripts.items():
        module, _, func = target.partition(":")
        assert module.split(".")[0] == pkg, f"{name} = {target}: not a module of {pkg}"
        base = SRC / pkg / Path(*module.split("."))
        path = base / "__init__.py" if base.is_dir() else base.with_suffix(".py")
        assert path.exists(), f"{name} = {target}: {path.relative_to(SRC)} does not exist"
        tree = ast.parse(path.read_text())
        defined = {
            n.name for n in tree.body if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)
        } | {
            (a.asname or a.name)
            for n in tree.body
            if isinstance(n, ast.ImportFrom)
            for a in n.names
        }
        assert func in defined, f"{name} = {target}: {path.name} defines no {func}()"
        if name.endswith("_node"):
            assert target == f"{pkg}.{name}:main", f"node entry point {name} = {target}"


@pytest.mark.parametrize("pkg", PACKAGES)
def test_every_node_is_a_component_the_container_can_load(pkg, monkeypatch):
    """Each ``*_node`` console script has its node class in the ``morvarid_components``
    entry points (morvarid_common.container), from the same module, and the installed
    metadata (the editable install here) says the same."""
    from importlib.metadata import entry_points

    kw = setup_kwargs(pkg, monkeypatch)
    scripts = console_scripts(kw)
    comps = {}
    for item in kw.get("entry_points", {}).get("morvarid_components", []):
        name, _, target = (s.strip() for s in item.partition("="))
        comps[name] = target
    nodes = {n for n in scripts if n.endswith("_node")}
    assert set(comps) == nodes, f"{pkg}: components {sorted(comps)} != node scripts {sorted(nodes)}"
    installed = {
        ep.name: ep.value
        for ep in entry_points(group="morvarid_components")
        if ep.value.split(".")[0] == pkg
    }
    assert installed == comps, f"{pkg}: reinstall (make setup): installed {installed}"
    for name, target in comps.items():
        module, _, cls = target.partition(":")
        assert module == scripts[name].partition(":")[0], f"{name}: {target} vs {scripts[name]}"
        path = SRC / pkg / Path(*module.split(".")).with_suffix(".py")
        classes = {n.name for n in ast.parse(path.read_text()).body if isinstance(n, ast.ClassDef)}
        assert cls in classes, f"{name} = {target}: {path.name} defines no class {cls}"


@pytest.mark.parametrize("pkg", PACKAGES)
def test_setup_cfg_installs_scripts_under_lib_package(pkg):
    cfg = configparser.ConfigParser()
    cfg.read(SRC / pkg / "setup.cfg")
    assert cfg.get("develop", "script_dir") == f"$base/lib/{pkg}"
    assert cfg.get("install", "install_scripts") == f"$base/lib/{pkg}"


@pytest.mark.parametrize("pkg", PACKAGES)
def test_tests_live_in_test_dir_with_role_prefixed_unique_names(pkg):
    assert (SRC / pkg / "test").is_dir()
    role = pkg.removeprefix("morvarid_")
    for f in (SRC / pkg / "test").glob("test_*.py"):
        assert f.name.startswith(f"test_{role}"), f"{f.relative_to(SRC)}: name it test_{role}_*"
    names = [f.name for p in PACKAGES for f in (SRC / p / "test").rglob("test_*.py")]
    assert len(names) == len(set(names)), "test file names must be unique across packages"


# --- imports <-> declared dependencies ----------------------------------------------------


@pytest.mark.parametrize("pkg", PACKAGES)
def test_imports_are_declared_dependencies(pkg):
    deps = dependencies(pkg)
    run = set(deps["depend"]) | set(deps["exec_depend"])
    test = run | set(deps["test_depend"])
    problems = []
    need_run, unknown_run = required_keys(pkg, module_files(pkg))
    need_test, unknown_test = required_keys(pkg, pkg_test_files(pkg))
    for line in unknown_run + unknown_test:
        problems.append(f"{line}: no verified rosdep key for it in test/data/rosdep_keys.yaml")
    for key, where in sorted(need_run.items()):
        if key not in run:
            problems.append(
                f"<exec_depend>{key}</exec_depend> missing (imported by {sorted(where)})"
            )
    for key, where in sorted(need_test.items()):
        if key not in test:
            problems.append(
                f"<test_depend>{key}</test_depend> missing (imported by {sorted(where)})"
            )
    assert not problems, f"{pkg}/package.xml:\n  " + "\n  ".join(problems)


@pytest.mark.parametrize("pkg", PACKAGES)
def test_declared_third_party_dependencies_are_imported(pkg):
    deps = dependencies(pkg)
    need_run, _ = required_keys(pkg, module_files(pkg))
    need_test, _ = required_keys(pkg, pkg_test_files(pkg))
    unused = [
        f"<exec_depend>{k}</exec_depend>: no module of {pkg} imports it"
        for k in set(deps["exec_depend"]) | set(deps["depend"])
        if k in KEYS and k not in need_run
    ] + [
        f"<test_depend>{k}</test_depend>: neither {pkg} nor its tests import it"
        for k in deps["test_depend"]
        if k in KEYS and k not in RUNNER_KEYS and k not in need_run and k not in need_test
    ]
    assert not unused, f"{pkg}/package.xml:\n  " + "\n  ".join(sorted(unused))


# --- profiles -----------------------------------------------------------------------------


def test_profile_nodes_are_declared_executables_and_parameter_files_are_installed(monkeypatch):
    profiles = sorted(SRC.glob("*/profiles/*.yaml"))
    assert any(p.stem == "boat" for p in profiles) and any(p.stem == "sim" for p in profiles)
    scripts = {pkg: console_scripts(setup_kwargs(pkg, monkeypatch)) for pkg in PACKAGES}
    problems = []
    for path in profiles:
        owner = path.parent.parent.name
        run = set(dependencies(owner)["exec_depend"]) | set(dependencies(owner)["depend"])
        where = path.relative_to(SRC)
        for node, spec in (yaml.safe_load(path.read_text()) or {}).get("nodes", {}).items():
            pkg, exe = spec.get("package"), spec.get("executable")
            if pkg not in PACKAGES:
                problems.append(f"{where}: {node}: {pkg} is not a workspace package")
                continue
            if pkg != owner and pkg not in run:
                problems.append(f"{where}: {node}: {owner} must <exec_depend> on {pkg}")
            if exe not in scripts[pkg]:
                problems.append(f"{where}: {node}: {pkg} has no console script {exe}")
            for ref in spec.get("parameters") or []:
                if "$(" in ref or Path(ref).is_absolute():
                    continue
                ref_pkg, _, rel = ref.partition("/")
                if ref_pkg not in PACKAGES or not (SRC / ref_pkg / rel).is_file():
                    problems.append(f"{where}: {node}: parameter file {ref} does not exist")
    assert not problems, "\n".join(problems)


# --- docker/Dockerfile --------------------------------------------------------------------


def test_dockerfile_builds_on_ros_jazzy_with_rosdep_and_colcon_and_launches_boat():
    instr = dockerfile_instructions()
    assert instr[0][0] == "FROM" and re.fullmatch(r"ros:jazzy-ros-base(@sha256:\w+)?", instr[0][1])
    runs = [rest for word, rest in instr if word == "RUN"]
    text = "\n".join(runs)
    assert "rosdep update" in text
    assert re.search(r"rosdep install --from-paths src --ignore-src .*-y", text)
    assert '--skip-keys "$MORVARID_PIP_KEYS"' in text
    assert "rosdep check --from-paths src --ignore-src" in text
    assert re.search(r"pip install .*\$MORVARID_PIP_PACKAGES", text)
    assert "PIP_BREAK_SYSTEM_PACKAGES=1" in " ".join(r for w, r in instr if w == "ENV")
    assert "colcon build" in text and "--symlink-install" not in text
    copies = [rest.split() for word, rest in instr if word == "COPY"]
    assert ["src/", "src/"] in copies
    cmd = [json.loads(rest) for word, rest in instr if word == "CMD"]
    assert cmd == [["morvarid", "launch", "boat"]]
    assert (SRC / "morvarid_bringup" / "profiles" / "boat.yaml").is_file()
    entry = [json.loads(rest) for word, rest in instr if word == "ENTRYPOINT"][-1][0]
    script = [c[0] for c in copies if c[-1] == entry]
    assert script, f"ENTRYPOINT {entry} is not copied in"
    body = (REPO / script[0]).read_text()
    assert "source /opt/morvarid_ws/install/setup.bash" in body and 'exec "$@"' in body
    assert "/opt/morvarid_ws/install/morvarid_bringup/lib/morvarid_bringup" in body


def test_dockerfile_pip_installs_exactly_the_declared_pip_keys_pinned_to_the_lock():
    args = dockerfile_args()
    skip = set(args["MORVARID_PIP_KEYS"].split())
    pins = {
        _norm(name): version
        for name, _, version in (p.partition("==") for p in args["MORVARID_PIP_PACKAGES"].split())
    }
    declared: dict[str, set[str]] = {}
    for pkg in PACKAGES:
        for names in dependencies(pkg).values():
            for name in names:
                if name in PIP_KEYS:
                    declared.setdefault(name, set()).add(pkg)
    problems = []
    for key in sorted(set(declared) - skip):
        problems.append(f"{sorted(declared[key])} declare {key}: add it to MORVARID_PIP_KEYS")
    for key in sorted(skip - set(declared)):
        problems.append(f"MORVARID_PIP_KEYS has {key}, which no package.xml declares")
    wanted = {_norm(d) for key in declared for d in KEYS[key]["noble"]["pip"]}
    wanted |= {_norm(d) for spec in NO_KEY.values() for d in spec["pip"]}  # no rosdep key
    for dist in sorted(wanted - set(pins)):
        problems.append(f"MORVARID_PIP_PACKAGES lacks {dist} (a declared pip key needs it)")
    for dist in sorted(set(pins) - wanted):
        problems.append(f"MORVARID_PIP_PACKAGES has {dist}, which no declared key needs")
    lock = lock_versions()
    for dist, version in sorted(pins.items()):
        if not version or lock.get(dist) != version:
            problems.append(f"{dist}=={version} but requirements.lock has {lock.get(dist)}")
    assert not problems, "docker/Dockerfile:\n  " + "\n  ".join(problems)
