"""pytest fixtures for process-level tests (loaded by the workspace conftest.py).

- ``ros_domain``: a ROS_DOMAIN_ID leased for this test only (file lock, see
  morvarid_common.testing), so concurrent test runs on one machine never cross.
- ``sensor_bag``: a simulated one-line bag with the raw sensor topics, made once.
- ``launch``: starts ``morvarid launch`` runs as subprocesses on that domain, each
  in its own session; at teardown every run is interrupted, then killed, and the test
  fails if any process of the run (found by its MORVARID_RUN_TAG environment
  variable MORVARID_RUN_DIR) is left behind.
- test tiers (markers ``unit``, ``node``, ``process``, registered in pyproject.toml):
  ``pytest_collection_modifyitems`` gives every test without an explicit tier mark the
  tier of what it uses (``classify``); ``make unit`` runs ``-m unit``.
"""

from __future__ import annotations

import inspect
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
from morvarid_common.testing import NodeProcesses, allocate_domain_id


@pytest.fixture
def ros_domain():
    lease = allocate_domain_id()
    try:
        yield lease.domain_id
    finally:
        lease.close()


def morvarid_command() -> list[str]:
    return [sys.executable, "-m", "morvarid_bringup.cli"]


def processes_of_run(run_dir: Path) -> list:
    """Live processes started by the launcher of ``run_dir`` (by MORVARID_RUN_DIR)."""
    import psutil

    target = str(Path(run_dir).resolve())
    found = []
    for p in psutil.process_iter(["pid"]):
        try:
            env = p.environ()
        except (psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess):
            continue
        if env.get("MORVARID_RUN_DIR") == target:
            try:
                if p.status() != psutil.STATUS_ZOMBIE:
                    found.append(p)
            except psutil.NoSuchProcess:
                pass
    return found


@dataclass
class LaunchRun:
    proc: subprocess.Popen
    run_dir: Path
    log_path: Path

    def wait(self, timeout: float) -> int:
        return self.proc.wait(timeout=timeout)

    def output(self) -> str:
        return self.log_path.read_text(errors="replace")

    def wait_for_output(self, text: str, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if text in self.output():
                return True
            if self.proc.poll() is not None:
                return text in self.output()
            time.sleep(0.1)
        return text in self.output()

    def signal(self, sig=signal.SIGINT) -> None:
        if self.proc.poll() is None:
            os.kill(self.proc.pid, sig)


class LaunchFactory:
    def __init__(self, domain_id: int, tmp_path: Path):
        self.domain_id = domain_id
        self.tmp_path = tmp_path
        self.runs: list[LaunchRun] = []

    def __call__(self, profile: str, *args: str, run_dir: Path | None = None) -> LaunchRun:
        run_dir = Path(run_dir or self.tmp_path / f"run{len(self.runs)}").resolve()
        run_dir.mkdir(parents=True, exist_ok=True)
        log_path = run_dir.parent / f"{run_dir.name}-launcher.log"
        cmd = [
            *morvarid_command(),
            "launch",
            profile,
            "--domain-id",
            str(self.domain_id),
            "--run-dir",
            str(run_dir),
            "--no-status",
            *args,
        ]
        env = dict(os.environ, PYTHONUNBUFFERED="1", ROS_DOMAIN_ID=str(self.domain_id))
        log = open(log_path, "wb")  # noqa: SIM115 - closed at teardown
        proc = subprocess.Popen(
            cmd, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True
        )
        run = LaunchRun(proc, run_dir, log_path)
        run._log = log  # type: ignore[attr-defined]
        self.runs.append(run)
        return run

    def cleanup(self) -> list[str]:
        """Stop every run; return descriptions of processes that were left behind."""
        leftovers = []
        for run in self.runs:
            if run.proc.poll() is None:
                run.signal(signal.SIGINT)
                try:
                    run.proc.wait(timeout=15)
                except subprocess.TimeoutExpired:
                    os.killpg(run.proc.pid, signal.SIGKILL)
                    run.proc.wait()
            deadline = time.monotonic() + 5.0
            left = processes_of_run(run.run_dir)
            while left and time.monotonic() < deadline:
                time.sleep(0.2)
                left = processes_of_run(run.run_dir)
            for p in left:
                try:
                    leftovers.append(f"{p.pid} {' '.join(p.cmdline())}")
                    p.kill()
                except Exception:
                    pass
            run._log.close()  # type: ignore[attr-defined]
        return leftovers


@pytest.fixture
def launch(ros_domain, tmp_path):
    factory = LaunchFactory(ros_domain, tmp_path)
    try:
        yield factory
    finally:
        leftovers = factory.cleanup()
    assert not leftovers, f"processes of the run were left behind: {leftovers}"


@pytest.fixture
def node_processes(ros_domain, tmp_path):
    with NodeProcesses(ros_domain, log_dir=tmp_path / "logs") as procs:
        yield procs


@pytest.fixture(scope="session")
def sensor_bag(tmp_path_factory):
    """A SIMULATED one-line survey bag with the raw sensor topics (read-only)."""
    from morvarid_bag import synthetic

    path = tmp_path_factory.mktemp("replay") / "sensors"
    synthetic.write_survey_bag(path, n_lines=1, length=12.0, rate=10.0, sensors=True)
    return path


# --- test tiers ---------------------------------------------------------------------------
TIERS = ("unit", "node", "process")
_PROCESS_FIXTURES = {"launch", "node_processes"}
_NODE_FIXTURES = {"ros_domain"}
_PROCESS_WORDS = ("subprocess", "Popen", "sys.executable", "NodeProcesses", "LaunchFactory")
_NODE_WORDS = ("NodeTestContext", "rclpy")
_ROOT = Path(__file__).resolve().parents[3]


def _sources(func, seen: set) -> list[str]:
    """The source of ``func`` and of the workspace functions it names, transitively."""
    func = inspect.unwrap(func)
    code = getattr(func, "__code__", None)
    if code is None or code in seen or not str(code.co_filename).startswith(str(_ROOT)):
        return []
    seen.add(code)
    try:
        out = [inspect.getsource(func)]
    except (OSError, TypeError):
        return []
    names = set(code.co_names) | {c.co_name for c in code.co_consts if inspect.iscode(c)}
    for name in names:
        obj = func.__globals__.get(name)
        if inspect.isfunction(obj):
            out += _sources(obj, seen)
        elif inspect.isclass(obj) and obj.__module__ == func.__module__:
            for member in vars(obj).values():
                if inspect.isfunction(member):
                    out += _sources(member, seen)
    return out


def classify(item) -> str:
    """``process`` (starts processes), ``node`` (rclpy nodes in the test's process) or
    ``unit``: by the fixtures it uses and the source of the test, its fixtures and the
    workspace functions they call."""
    names = set(getattr(item, "fixturenames", ()))
    if names & _PROCESS_FIXTURES:
        return "process"
    seen: set = set()
    text = _sources(getattr(item, "obj", None), seen)
    info = getattr(item, "_fixtureinfo", None)
    for defs in info.name2fixturedefs.values() if info else ():
        for d in defs:
            text += _sources(d.func, seen)
    body = "\n".join(text)
    if any(w in body for w in _PROCESS_WORDS):
        return "process"
    if names & _NODE_FIXTURES or any(w in body for w in _NODE_WORDS):
        return "node"
    return "unit"


# Pure tests that simulate whole surveys, or fuzz with thousands of examples: tens of
# seconds each. Marked ``slow`` (beside their tier) so ``make unit`` leaves them out;
# ``make test`` runs them. A node id matches by prefix (a file, or one test of it).
SLOW = (
    "src/morvarid_ekf/test/test_ekf_survey.py",
    "src/morvarid_guidance/test/test_guidance_closed_loop.py",
    "src/morvarid_report/test/test_report_bathy.py::test_bathy_on_a_simulated_bag_with_sonars",
    "src/morvarid_report/test/test_report.py::test_against_puts_two_runs_side_by_side",
    "src/morvarid_report/test/test_report_bags.py",
    "src/morvarid_sim/test/test_sim_sentences.py::test_gnss_error_model_statistics",
    "src/morvarid_ekf/test/test_ekf_filter.py::test_ekf_out_of_order_input_is_folded_in_exactly",
    "src/morvarid_ekf/test/test_ekf_kernels.py::test_compiled_and_numpy_paths_agree_over_a_survey",
    "src/morvarid_drivers/test/test_drivers_board.py::test_fuzz_",
    "src/morvarid_drivers/test/test_drivers_fuzz.py",
)


# The tests that took over 25 s in a ``make test`` on this 2-core machine kind
# (2026-12-22, ``--durations``), longest first: started first, one per free worker.
LONGEST = (
    "src/morvarid_bringup/test/test_bringup_restart.py::test_recorder_killed_mid_survey",
    "src/morvarid_bringup/test/test_bringup_sim_survey.py",
    "src/morvarid_campaign/test/test_campaign_runner.py::test_a_graph_sample_runs",
    "src/morvarid_bringup/test/test_bringup_control_process.py::test_mission_sent_by",
    "src/morvarid_bringup/test/test_bringup_tell_user.py::test_two_simulated_runs",
    "src/morvarid_report/test/test_report_replay_fidelity.py",
    "src/morvarid_console/test/test_console_survey_process.py",
    "src/morvarid_bringup/test/test_bringup_board_process.py",
    "src/morvarid_ident/test/test_ident_claims.py::test_misalignment_and_cross_current",
    "src/morvarid_bringup/test/test_bringup_colcon.py",
    "src/morvarid_bringup/test/test_bringup_control_process.py::test_rc_gui_loss",
    "src/morvarid_ekf/test/test_ekf_process.py",
    "src/morvarid_campaign/test/test_campaign_ray.py::test_ray_gives_the_pool_table",
)

# Modules whose module fixture costs seconds (a colcon build, simulated surveys): kept on
# one worker under ``--dist loadgroup`` (``pytest_xdist_make_scheduler``) so the fixture
# is made once.
ONE_WORKER = (
    "src/morvarid_bringup/test/test_bringup_colcon.py",
    "src/morvarid_guidance/test/test_guidance_closed_loop.py",
    "src/morvarid_ekf/test/test_ekf_survey.py",
    "src/morvarid_ident/test/test_ident_claims.py",
    "src/morvarid_report/test/test_report_bags.py",
)


def pytest_collection_modifyitems(config, items):
    for item in items:
        if not any(item.get_closest_marker(t) for t in TIERS):
            item.add_marker(getattr(pytest.mark, classify(item)))
        if item.nodeid.startswith(SLOW):
            item.add_marker(pytest.mark.slow)
    # longest first (``LONGEST``), then the modules that start processes or simulate
    # surveys, then the rest: with ``-n auto`` (make test) the workers share the long
    # tests out first and the short ones fill in at the end
    heavy = {
        item.nodeid.split("::")[0]
        for item in items
        if item.get_closest_marker("process") or item.get_closest_marker("slow")
    }

    def rank(item):
        first = next((i for i, p in enumerate(LONGEST) if item.nodeid.startswith(p)), None)
        if first is not None:
            return (0, first)
        return (1 if item.nodeid.split("::")[0] in heavy else 2, 0)

    items.sort(key=rank)


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_make_scheduler(config, log):
    """``--dist loadgroup``: every test its own work unit, in collection order (longest
    first), but each ``ONE_WORKER`` module one unit. (xdist 3.8's own loadgroup renames
    ``item._nodeid``, which pytest 9 no longer reads, so its ``xdist_group`` marks do not
    group.)"""
    if config.getvalue("dist") != "loadgroup":
        return None
    from xdist.scheduler import LoadScopeScheduling

    class ModuleGroups(LoadScopeScheduling):
        def _split_scope(self, nodeid: str) -> str:
            module = nodeid.split("::")[0]
            return module if module in ONE_WORKER else nodeid

    config.option.loadscopereorder = False  # keep the collection's order
    return ModuleGroups(config, log)
