"""Shared ROS 2 adapter helpers for the Morvarid nodes.

Pure logic lives in the other packages' modules without any rclpy import; this package
holds the few pieces every thin node adapter needs: typed parameter declaration into a
frozen config dataclass, a 1 Hz diagnostics helper, time conversions and a ``main``
runner with the Jazzy shutdown rules (``rclpy.init()`` returns None; use try/finally
with ``rclpy.try_shutdown()``; catch ``ExternalShutdownException`` and
``KeyboardInterrupt``).
"""
