"""``main()`` for a node process with Jazzy's init/shutdown rules."""

from __future__ import annotations

import os
import sys

from .faults import PROCESS_FAULTS, FaultBudget

EXECUTOR_ENV = "MORVARID_EXECUTOR"
EXECUTORS = ("events", "single")
FAULT_LIMIT = (10, 10.0)  # InvalidHandle dispatch errors survived within that many s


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
    spin; the node is destroyed and rclpy shut down in every case, with further SIGINTs
    ignored while that runs (SIGTERM still ends the process). Returns the process
    exit code: 0 on a requested shutdown, 1 when the node failed to start or raised.
    """
    return run_nodes([("", node_factory)], args)


def run_nodes(factories, args=None, on_done=None, fault_limit=FAULT_LIMIT) -> int:
    """``run_node`` for several nodes in one process and one executor (a container).

    ``factories`` are ``(label, factory)`` pairs, created in order (a label names the
    node in errors). A node whose ``done()`` turns true ends the spin with its
    ``exit_code``, unless ``on_done(label, code)`` returns False: then only that node is
    taken out (closed, destroyed) and the others go on. Every node created is closed
    (``close()``, if it has one) and destroyed, in reverse order, whatever happens.

    An ``InvalidHandle`` out of ``spin_once`` (the executor dispatched an event of an
    entity whose destruction was requested) does not end the process: it is logged with
    the entity and its node, counted (``morvarid_common.faults``, on ``/diagnostics``),
    and the spin goes on; more than ``fault_limit[0]`` of them within ``fault_limit[1]``
    s end the process with exit code 1. Any other exception from a callback still ends
    it (exit 1): the node's state after it is unknown, and the launcher's ``on_exit``
    policy decides what happens next (stop the boat, or restart the node).
    """
    import rclpy
    from rclpy.exceptions import InvalidHandle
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
        budget = FaultBudget(*fault_limit)
        while rclpy.ok():
            try:
                executor.spin_once(timeout_sec=0.1)
            except InvalidHandle as exc:
                # an event of an entity being destroyed, still queued in the executor:
                # the entity is gone, the executor goes on (issue 21). Bounded: a storm
                # of them is a bug, not a race.
                if not _survive(exc, nodes, budget, fault_limit):
                    code = 1
                    break
                continue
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
        # the stop was asked: a second Ctrl-C (or the launcher's) must not cut the close
        # short (a recorder finishing its bag); SIGTERM and SIGKILL still end it
        previous = _ignore_sigint()
        try:
            for node in reversed(nodes):
                _close(node)
            rclpy.try_shutdown()
        finally:
            _restore_sigint(previous)
    return code


def _ignore_sigint():
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGINT, signal.SIG_IGN)


def _restore_sigint(previous) -> None:
    import signal

    if previous is not None:
        signal.signal(signal.SIGINT, previous)


def describe_failed_entity(exc: BaseException, nodes) -> tuple[str, str]:
    """(node name or "", a description) of the entity an executor exception came from.

    The innermost ``self`` in the traceback that is an rclpy entity (an event handler, a
    subscription, a timer...); its topic and node from the nodes' entities, or, for a
    destroyed one the nodes no longer list, from rclpy's default event callback (which
    holds the topic name and the node's logger).
    """
    from rclpy.client import Client
    from rclpy.service import Service
    from rclpy.subscription import Subscription
    from rclpy.timer import Timer
    from rclpy.waitable import Waitable

    kinds = (Waitable, Subscription, Timer, Client, Service)
    entity = None
    tb = exc.__traceback__
    while tb is not None:
        candidate = tb.tb_frame.f_locals.get("self")
        if isinstance(candidate, kinds):
            entity = candidate
        tb = tb.tb_next
    if entity is None:
        return "", f"unknown entity ({type(exc).__name__}: {exc})"
    what = type(entity).__name__
    event = getattr(entity, "event_type", None)
    if event is not None:
        what += f" {getattr(event, 'name', event)}"
    topic, node_name = "", ""
    for node in nodes:
        for ent in list(node.subscriptions) + list(node.publishers):
            if entity is ent or entity in getattr(ent, "event_handlers", ()):
                try:
                    topic = ent.topic_name
                except Exception:
                    topic = "?"
                node_name = node.get_name()
        if entity in list(node.timers) + list(node.waitables):
            node_name = node_name or node.get_name()
    callback = getattr(entity, "callback", None)
    cells = dict(
        zip(
            getattr(getattr(callback, "__code__", None), "co_freevars", ()),
            (c.cell_contents for c in (getattr(callback, "__closure__", None) or ())),
            strict=False,
        )
    )
    topic = topic or str(cells.get("topic_name", ""))
    if not node_name and hasattr(cells.get("logger"), "name"):
        node_name = str(cells["logger"].name).split(".")[-1]
    where = f" of topic {topic}" if topic else ""
    return node_name, f"{what}{where} ({type(exc).__name__}: {exc})"


def _survive(exc, nodes, budget: FaultBudget, fault_limit) -> bool:
    """Log and count one dispatch error; False when the budget is exceeded."""
    import time

    node_name, what = describe_failed_entity(exc, nodes)
    PROCESS_FAULTS.record(node_name, what)
    n = PROCESS_FAULTS.total()
    text = (
        f"executor dispatched an event of an entity being destroyed: {what}; skipped, "
        f"spinning on ({n} in this process)"
    )
    logger = next((x.get_logger() for x in nodes if x.get_name() == node_name), None)
    if logger is not None:
        logger.error(text)
    else:
        print(f"error: {f'node {node_name}: ' if node_name else ''}{text}", file=sys.stderr)
    if budget.record(time.monotonic()):
        return True
    print(
        f"error: more than {fault_limit[0]} executor dispatch errors within "
        f"{fault_limit[1]:g} s: stopping (last: {what})",
        file=sys.stderr,
        flush=True,
    )
    return False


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
