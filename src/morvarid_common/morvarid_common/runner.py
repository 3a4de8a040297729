"""``main()`` for a node process with Jazzy's init/shutdown rules."""

from __future__ import annotations

import sys


def run_node(node_factory, args=None) -> int:
    """Create the node with ``node_factory()`` and spin it until shutdown.

    SIGINT and SIGTERM shut the context down (rclpy's signal handlers), which ends the
    spin; the node is destroyed and rclpy shut down in every case. Returns the process
    exit code: 0 on a requested shutdown, 1 when the node failed to start or raised.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    rclpy.init(args=args if args is not None else sys.argv)
    node = None
    code = 0
    try:
        node = node_factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        done = getattr(node, "done", None)
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
            if done is not None and done():
                code = int(getattr(node, "exit_code", 0))
                break
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:  # bad configuration: say it clearly, no traceback
        print(f"error: {exc}", file=sys.stderr, flush=True)
        code = 1
    except Exception:
        import traceback

        traceback.print_exc()
        code = 1
    finally:
        if node is not None:
            close = getattr(node, "close", None)
            if callable(close):
                try:
                    close()
                except Exception:
                    pass
            node.destroy_node()
        rclpy.try_shutdown()
    return code
