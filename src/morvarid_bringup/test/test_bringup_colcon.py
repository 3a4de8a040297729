"""`colcon build` of the workspace, as on the boat's ROS 2 Jazzy install (and in docker/).

Builds a copy of src/ with colcon (plain build, as docker/Dockerfile does) using this
venv's Python, then checks what a ROS install relies on: console scripts under
install/<pkg>/lib/<pkg>/, package.xml, the ament index marker, config/ and profiles/
under install/<pkg>/share/<pkg>/, the modules importable from the install tree alone
after `source install/setup.bash`, the installed `morvarid` command finding its profiles
through the ament index, and the launcher resolving every node executable of the boat
and sim profiles to the colcon-installed one.

colcon comes from PyPI (colcon-common-extensions, listed in requirements.in). Note:
colcon-core >= 0.20 requires setuptools < 80, so with this venv's setuptools the
resolver takes colcon-core 0.19.0; that builds ament_python packages fine, but
`--symlink-install` does not work with setuptools >= 80 (`setup.py develop` was
removed), which is why the plain build is what is tested. About 5 s here.
"""

from __future__ import annotations

import ast
import json
import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

TEST_DIR = Path(__file__).resolve().parent
SRC = TEST_DIR.parents[1]
PACKAGES = sorted(p.parent.name for p in SRC.glob("*/package.xml"))
COLCON = [
    sys.executable,
    "-c",
    "import sys; from colcon_core.command import main; sys.exit(main())",
]
# environment variables of an outer ROS/colcon environment that must not leak into the build
LEAKY = ("AMENT_PREFIX_PATH", "COLCON_PREFIX_PATH", "CMAKE_PREFIX_PATH", "PYTHONPATH")


def _console_scripts(pkg: str) -> dict[str, str]:
    """console_scripts of a package's setup.py, read without running it."""
    tree = ast.parse((SRC / pkg / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == "entry_points":
            value = ast.literal_eval(node.value)
            return {
                name.strip(): target.strip()
                for name, _, target in (s.partition("=") for s in value.get("console_scripts", []))
            }
    return {}


def _clean_env(home: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in LEAKY}
    env["COLCON_HOME"] = str(home)
    return env


@pytest.fixture(scope="module")
def ws(tmp_path_factory) -> Path:
    try:
        import colcon_core  # noqa: F401
    except ImportError:
        pytest.fail(
            f"colcon is not installed for {sys.executable}: add colcon-common-extensions to "
            "requirements.in and run `make lock` (see the note at the top of this file)"
        )
    root = tmp_path_factory.mktemp("colcon_ws")
    shutil.copytree(
        SRC,
        root / "src",
        ignore=shutil.ignore_patterns("*.egg-info", "__pycache__", ".pytest_cache"),
    )
    proc = subprocess.run(
        [*COLCON, "--log-base", "log", "build", "--base-paths", "src"],
        cwd=root,
        env=_clean_env(root / ".colcon"),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, (
        f"colcon build failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}"
    )
    return root


def _in_install_env(ws: Path, command: str) -> subprocess.CompletedProcess:
    """Run a shell command after `source install/setup.bash`, from outside the workspace."""
    return subprocess.run(
        ["bash", "-c", f"source {ws}/install/setup.bash && {command}"],
        cwd=ws.parent,
        env=_clean_env(ws / ".colcon"),
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_colcon_installs_console_scripts_under_lib_package(ws):
    found = 0
    for pkg in PACKAGES:
        for name in _console_scripts(pkg):
            exe = ws / "install" / pkg / "lib" / pkg / name
            assert exe.is_file() and os.access(exe, os.X_OK), f"{exe} missing or not executable"
            shebang = exe.read_text().splitlines()[0]
            assert shebang == f"#!{sys.executable}", f"{exe}: {shebang}"
            found += 1
    assert found >= 10  # the node executables plus the morvarid command line


def test_colcon_installs_package_xml_marker_config_and_profiles(ws):
    for pkg in PACKAGES:
        share = ws / "install" / pkg / "share"
        assert (share / "ament_index" / "resource_index" / "packages" / pkg).is_file()
        assert (share / pkg / "package.xml").read_bytes() == (
            SRC / pkg / "package.xml"
        ).read_bytes()
        for sub in ("config", "profiles"):
            for src_file in (SRC / pkg / sub).rglob("*"):
                if src_file.is_file():
                    rel = src_file.relative_to(SRC / pkg)
                    dst = share / pkg / rel
                    assert dst.is_file(), f"{pkg}/{rel} is not installed under share/{pkg}/"
                    assert dst.read_bytes() == src_file.read_bytes()


def test_installed_modules_import_from_the_install_tree(ws):
    modules = sorted(
        {pkg for pkg in PACKAGES}
        | {t.partition(":")[0] for pkg in PACKAGES for t in _console_scripts(pkg).values()}
    )
    code = (
        "import importlib, json; "
        f"print(json.dumps({{m: importlib.import_module(m).__file__ for m in {modules!r}}}))"
    )
    proc = _in_install_env(ws, f"{sys.executable} -c {shlex.quote(code)}")
    assert proc.returncode == 0, proc.stderr[-4000:]
    files = json.loads(proc.stdout.strip().splitlines()[-1])
    for mod, path in files.items():
        assert Path(path).is_relative_to(ws / "install"), f"{mod} imported from {path}"


def test_installed_morvarid_command_reads_profiles_from_the_install_share(ws):
    exe = ws / "install" / "morvarid_bringup" / "lib" / "morvarid_bringup" / "morvarid"
    proc = _in_install_env(ws, f"{exe} profiles")
    assert proc.returncode == 0, proc.stderr[-4000:]
    listed = {line.split()[0] for line in proc.stdout.splitlines() if line.strip()}
    assert {"boat", "sim"} <= listed
    code = "from morvarid_bringup.profiles import profiles_dir; print(profiles_dir())"
    proc = _in_install_env(ws, f"{sys.executable} -c {shlex.quote(code)}")
    assert proc.returncode == 0, proc.stderr[-4000:]
    share = ws / "install" / "morvarid_bringup" / "share" / "morvarid_bringup" / "profiles"
    assert Path(proc.stdout.strip()) == share


def test_launcher_resolves_profile_executables_to_the_colcon_install(ws):
    wanted = []
    for name in ("boat", "sim"):
        profile = yaml.safe_load(
            (SRC / "morvarid_bringup" / "profiles" / f"{name}.yaml").read_text()
        )
        wanted += [(s["package"], s["executable"]) for s in profile["nodes"].values()]
    code = (
        "import json; from morvarid_bringup.launcher import find_executable; "
        f"print(json.dumps([find_executable(p, e) for p, e in {sorted(set(wanted))!r}]))"
    )
    proc = _in_install_env(ws, f"{sys.executable} -c {shlex.quote(code)}")
    assert proc.returncode == 0, proc.stderr[-4000:]
    paths = json.loads(proc.stdout.strip().splitlines()[-1])
    for (pkg, exe), path in zip(sorted(set(wanted)), paths, strict=True):
        assert Path(path) == ws / "install" / pkg / "lib" / pkg / exe
