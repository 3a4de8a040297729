"""Filter `pip freeze` output into requirements.lock.

The ROS 2 wheels (``ros-<name>``) also register a second distribution under the bare
ROS package name (``action_msgs``, ``rclpy``...), which is not on the index by itself;
pip freeze lists both, so the bare twins are dropped. pip/setuptools/wheel are left to
the venv.
"""

import sys

lines = [ln.strip() for ln in sys.stdin if ln.strip() and not ln.startswith("#")]
names = {ln.split("==")[0].lower().replace("_", "-") for ln in lines}
print("# Exact versions resolved from requirements.in with Python 3.11 (pip freeze).")
print("# Regenerate with `make lock`.")
for ln in lines:
    name = ln.split("==")[0].lower().replace("_", "-")
    if name in {"pip", "setuptools", "wheel"} or "ros-" + name in names:
        continue
    print(ln)
