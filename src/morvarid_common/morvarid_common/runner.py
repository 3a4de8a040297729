"""``main()`` for a node process with Jazzy's init/shutdown rules."""

from __future__ import annotations

import os
import sys

EXECUTOR_ENV = "MORVARID_EXECUTOR"
EXECUTORS = ("events", "single")


def executor_kind(node=None) -> str:
    """The executor a node process uses: ``$MORVARID_EXECUTOR`` (``events``, the
    default, or ``single``), ``single`` where rclpy has no EventsExecutor or the node
    has guard conditions (which the EventsExecutor of Jazzy does not support)."""
    kind = os.environ.get(EXECUTOR_ENV, "") or "events"
    if kind not in EXECUTORS:
        raise ValueError(f"{EXECUTOR_ENV}={kind!r}: expected one of {', '.join(EXECUTORS)}")
    if kind == "events":
        try:
            import rclpy.experimental  # noqa: F401
        except ImportError:
            return "single"
        if node is not None and list(node.guards):
            return "single"
    return kind


def make_executor(nodes, context=None):
    """rclpy's EventsExecutor (C++ event queue: no wait set rebuilt in Python on every
    wake-up) or the SingleThreadedExecutor, see ``executor_kind``, with ``nodes`` (one
    node or several) added; on ``context`` (default: rclpy's global context)."""
    nodes = list(nodes) if isinstance(nodes, list | tuple) else [nodes]
    kinds = {executor_kind(n) for n in nodes}
    if kinds == {"events"}:
        from rclpy.experimental import EventsExecutor

        executor = EventsExecutor(context=context)
    else:
        from rclpy.executors import SingleThreadedExecutor

        executor = SingleThreadedExecutor(context=context)
    for n in nodes:
        executor.add_node(n)
    return executor


def run_node(node_factory, args=None) -> int:
    """Create the node with ``node_factory()`` and spin it until shutdown.

    SIGINT and SIGTERM shut the context down (rclpy's signal handlers), which ends the
    spin; the node is destroyed and rclpy shut down in every case. Returns the process
    exit code: 0 on a requested shutdown, 1 when the node failed to start or raised.
    """
    return run_nodes([("", node_factory)], args)


def run_nodes(factories, args=None, on_done=None) -> int:
    """``run_node`` for several nodes in one process and one executor (a container).

    ``factories`` are ``(label, factory)`` pairs, created in order (a label names the
    node in errors). A node whose ``done()`` turns true ends the spin with its
    ``exit_code``, unless ``on_done(label, code)`` returns False: then only that node is
    taken out (closed, destroyed) and the others go on. Every node created is closed
    (``close()``, if it has one) and destroyed, in reverse order, whatever happens.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException

    rclpy.init(args=args if args is not None else sys.argv)
    nodes: list = []
    code = 0
    label = ""
    try:
        for label, factory in factories:  # noqa: B007 - label names a failure below
            nodes.append(factory())
        label = ""
        executor = make_executor(nodes)
        watch = [
            (lbl, n, n.done)
            for (lbl, _), n in zip(factories, nodes, strict=True)
            if callable(getattr(n, "done", None))
        ]
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
            finished = next(((lbl, n, d) for lbl, n, d in watch if d()), None)
            if finished is not None:
                lbl, node, _ = finished
                code = int(getattr(node, "exit_code", 0))
                if on_done is None or on_done(lbl, code) is not False:
                    break
                watch.remove(finished)  # this node alone ends; the others go on
                executor.remove_node(node)
                nodes.remove(node)
                _close(node)
                if not nodes:
                    break
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:  # bad configuration: say it clearly, no traceback
        where = f"{label}: " if label else ""
        print(f"error: {where}{exc}", file=sys.stderr, flush=True)
        code = 1
    except Exception:
        import traceback

        if not label and not rclpy.ok():
            # SIGINT/SIGTERM shut the context down inside spin_once (after the ok()
            # check): the SingleThreadedExecutor then fails to build its wait set
            # (RCLError). That is the requested shutdown, not a failure.
            code = 0
        else:
            if label:
                print(f"error: node {label} failed to start:", file=sys.stderr, flush=True)
            traceback.print_exc()
            code = 1
    finally:
        for node in reversed(nodes):
            _close(node)
        rclpy.try_shutdown()
    return code


def _close(node) -> None:
    """``close()`` (if the node has one) and ``destroy_node()``, errors ignored."""
    close = getattr(node, "close", None)
    if callable(close):
        try:
            close()
        except Exception:
            pass
    try:
        node.destroy_node()
    except Exception:
        pass
