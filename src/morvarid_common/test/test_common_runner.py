"""The node runner and the container entry point: executor choice, SIGINT, failures.

rclpy's EventsExecutor ``spin()`` never returns after SIGINT and then busy-loops at a
full core (seen here, and in ../shared/design/node-graph.md); the runner never calls it:
it spins with ``spin_once(timeout)`` and checks ``rclpy.ok()``. These tests run a real
process with the runner's default executor and check that SIGINT and SIGTERM end it
promptly, cleanly and without burning CPU on the way.
"""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import psutil
import pytest
from morvarid_common import container, runner
from morvarid_common.testing import allocate_domain_id

NODE_SCRIPT = textwrap.dedent(
    """
    import sys
    from rclpy.node import Node
    from morvarid_common.runner import executor_kind, run_nodes

    class Ticker(Node):
        def __init__(self, name):
            super().__init__(name)
            self.ticks = 0
            self.create_timer(0.01, self._tick)

        def _tick(self):
            self.ticks += 1
            if self.ticks == 20:
                print("ticking with", executor_kind(self), flush=True)

    sys.exit(run_nodes([("a", lambda: Ticker("a")), ("b", lambda: Ticker("b"))]))
    """
)


def _start(tmp_path, env_extra=None, text=NODE_SCRIPT):
    script = tmp_path / "node.py"
    script.write_text(text)
    lease = allocate_domain_id()
    env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id), **(env_extra or {}))
    proc = subprocess.Popen(
        [sys.executable, str(script)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        env=env,
        start_new_session=True,
        text=True,
    )
    return proc, lease


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize("kind", ["events", "single"])
def test_a_signal_ends_a_runner_process_promptly_and_cleanly(tmp_path, sig, kind):
    proc, lease = _start(tmp_path, {runner.EXECUTOR_ENV: kind})
    try:
        line = proc.stdout.readline()  # the timers tick: the executor runs both nodes
        assert line.strip() == f"ticking with {kind}", line
        t0 = time.monotonic()
        os.kill(proc.pid, sig)
        code = proc.wait(timeout=10)
        took = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            cpu = psutil.Process(proc.pid).cpu_percent(interval=1.0)
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            pytest.fail(f"{kind}: still running 10 s after {sig.name} ({cpu:.0f} % CPU)")
        lease.close()
    assert code == 0, proc.stdout.read()
    assert took < 3.0, f"{kind}: {took:.2f} s to stop after {sig.name}"


def test_executor_kind_from_the_environment(monkeypatch):
    monkeypatch.delenv(runner.EXECUTOR_ENV, raising=False)
    assert runner.executor_kind() == "events"
    monkeypatch.setenv(runner.EXECUTOR_ENV, "single")
    assert runner.executor_kind() == "single"
    monkeypatch.setenv(runner.EXECUTOR_ENV, "multi")
    with pytest.raises(ValueError, match="expected one of events, single"):
        runner.executor_kind()


def test_container_refuses_bad_specs_with_a_reason(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"name": "x", "nodes": [{"name": "a"}]}))
    assert container.main([str(bad)]) == 1
    assert "lacks ['executable', 'package', 'ros_args']" in capsys.readouterr().err
    unknown = tmp_path / "unknown.json"
    unknown.write_text(
        json.dumps(
            {
                "name": "x",
                "nodes": [
                    {"name": "a", "package": "morvarid_x", "executable": "no_node", "ros_args": []}
                ],
            }
        )
    )
    assert container.main([str(unknown)]) == 1
    assert "no node 'no_node' of package morvarid_x" in capsys.readouterr().err
    assert container.main([]) == 2


DONE_SCRIPT = textwrap.dedent(
    """
    import sys
    from rclpy.node import Node
    from morvarid_common.runner import run_nodes

    class Finisher(Node):
        def __init__(self, name, after, code):
            super().__init__(name)
            self.ticks, self.after, self.exit_code = 0, after, code
            self.create_timer(0.01, self._tick)

        def _tick(self):
            self.ticks += 1

        def done(self):
            return self.ticks >= self.after

        def close(self):
            print("closed", self.get_name(), self.ticks, flush=True)

    def on_done(label, code):
        print("done", label, code, flush=True)
        return label != "early"  # the early one ends alone, the late one ends the run

    sys.exit(run_nodes([("early", lambda: Finisher("early", 5, 0)),
                        ("late", lambda: Finisher("late", 40, 3))], on_done=on_done))
    """
)


def test_a_finished_node_ends_alone_when_on_done_says_so(tmp_path):
    script = tmp_path / "finisher.py"
    script.write_text(DONE_SCRIPT)
    lease = allocate_domain_id()
    try:
        out = subprocess.run(
            [sys.executable, str(script)],
            capture_output=True,
            text=True,
            timeout=60,
            env=dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id)),
        )
    finally:
        lease.close()
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith(("done", "closed"))]
    # early finishes and is closed at once; late keeps ticking to 40, then ends the run
    assert [ln.split()[:2] for ln in lines] == [
        ["done", "early"],
        ["closed", "early"],
        ["done", "late"],
        ["closed", "late"],
    ], out.stdout + out.stderr
    assert int(lines[3].split()[2]) >= 40
    assert out.returncode == 3


RACE_SCRIPT = textwrap.dedent(
    """
    import sys, time
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String
    from morvarid_common.diagnostics import DiagnosticsTimer, Status
    from morvarid_common.runner import run_nodes

    REL = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    BEST = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)

    class Racer(Node):
        # destroys a subscription while the EventsExecutor holds a queued QoS event of
        # it (rclpy's default incompatible-QoS handler), ``rounds`` times
        def __init__(self, rounds):
            super().__init__("racer")
            self.rounds, self.done_rounds, self.ticks, self.sub = rounds, 0, 0, None
            self.pubs = []
            self.create_timer(0.05, self._step)
            self.create_timer(0.01, self._tick)
            self.diag = DiagnosticsTimer(self, lambda: Status(0, "ok"), period=0.2)

        def _tick(self):
            self.ticks += 1
            if self.ticks % 50 == 0:
                print("ticks", self.ticks, flush=True)

        def _step(self):
            if self.done_rounds >= self.rounds:
                return
            topic = f"race{self.done_rounds}"
            if self.sub is None:  # registered by the executor before the next step
                self.sub = self.create_subscription(String, topic, lambda m: None, REL)
                return
            self.pubs.append(self.create_publisher(String, topic, BEST))
            time.sleep(0.2)  # the middleware queues the incompatible-QoS event meanwhile
            self.destroy_subscription(self.sub)
            self.sub = None
            self.done_rounds += 1
            print("destroyed", self.done_rounds, flush=True)

    sys.exit(run_nodes([("racer", lambda: Racer(int(sys.argv[1])))], fault_limit=(5, 60.0)))
    """
)


def _race(tmp_path, rounds: int, lease):
    script = tmp_path / "racer.py"
    script.write_text(RACE_SCRIPT)
    return subprocess.Popen(
        [sys.executable, str(script), str(rounds)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        env=dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id), RCUTILS_COLORIZED_OUTPUT="0"),
        start_new_session=True,
        text=True,
    )


def _kill(proc) -> str:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    out, _ = proc.communicate()
    return out


def test_an_event_of_a_destroyed_subscription_is_logged_counted_and_survived(tmp_path):
    """Issue 21: the EventsExecutor raised InvalidHandle out of spin_once, and the node
    process died. Now the runner names the entity, counts it on /diagnostics and spins on.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    from morvarid_common.testing import NodeTestContext

    lease = allocate_domain_id()
    proc = _race(tmp_path, 2, lease)
    lines: list[str] = []
    try:
        with NodeTestContext(domain_id=lease.domain_id) as ctx:
            from rclpy.node import Node

            listener = Node("listener", context=ctx.context)
            seen = {}

            def on_diag(msg):
                for s in msg.status:
                    if s.name == "racer: executor":
                        seen.update({kv.key: kv.value for kv in s.values})

            listener.create_subscription(DiagnosticArray, "diagnostics", on_diag, 10)
            ctx.add(listener)
            # read the process's output: both rounds done, then the timers still tick
            end = time.monotonic() + 60.0
            while time.monotonic() < end and proc.poll() is None:
                line = proc.stdout.readline()
                lines.append(line)
                done = any(ln.startswith("destroyed 2") for ln in lines)
                if done and sum(ln.startswith("ticks") for ln in lines[-5:]) >= 2:
                    break
            assert proc.poll() is None, "".join(lines) + _kill(proc)
            assert ctx.spin_until(lambda: int(seen.get("dispatch_errors", 0)) >= 1, 10.0)
        os.kill(proc.pid, signal.SIGINT)
        code = proc.wait(timeout=10)
    finally:
        out = "".join(lines) + _kill(proc)
        lease.close()
    assert code == 0, out
    errors = [ln for ln in out.splitlines() if "executor dispatched an event" in ln]
    assert errors, out
    assert "EventHandler RCL_SUBSCRIPTION_REQUESTED_INCOMPATIBLE_QOS of topic" in errors[0]
    assert "[racer]" in errors[0] and "InvalidHandle" in errors[0]
    assert "EventHandler" in seen["last"]


def test_a_storm_of_dispatch_errors_still_ends_the_process_with_an_error(tmp_path):
    lease = allocate_domain_id()
    proc = _race(tmp_path, 40, lease)
    try:
        code = proc.wait(timeout=90)
    finally:
        out = _kill(proc)
        lease.close()
    assert code == 1, out
    assert "more than 5 executor dispatch errors within 60 s: stopping" in out
    assert out.count("executor dispatched an event") == 6


SLOW_CLOSE_SCRIPT = textwrap.dedent(
    """
    import sys, time
    from rclpy.node import Node
    from morvarid_common.runner import run_nodes

    class SlowClose(Node):
        def __init__(self):
            super().__init__("slow_close")
            self.create_timer(0.05, lambda: print("up", flush=True))

        def close(self):  # a recorder finishing its bag
            print("closing", flush=True)
            time.sleep(1.5)
            print("closed", flush=True)

    sys.exit(run_nodes([("a", SlowClose)]))
    """
)


def test_a_second_sigint_does_not_cut_the_close_short(tmp_path):
    proc, lease = _start(tmp_path, text=SLOW_CLOSE_SCRIPT)
    try:
        assert proc.stdout.readline().strip() == "up"
        os.kill(proc.pid, signal.SIGINT)
        for line in proc.stdout:
            if line.strip() == "closing":
                break
        os.kill(proc.pid, signal.SIGINT)  # the launcher's, or an impatient Ctrl-C
        out = proc.stdout.read()
        code = proc.wait(timeout=20)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        lease.close()
    assert "closed" in out and "KeyboardInterrupt" not in out, out
    assert code == 0
