#!/bin/bash
# Container entrypoint: the ROS 2 Jazzy environment, then the Morvarid workspace overlay,
# then the given command (default: morvarid launch boat).
set -e
source "/opt/ros/${ROS_DISTRO}/setup.bash" --
source /opt/morvarid_ws/install/setup.bash
# colcon installs console scripts under lib/<package>/ (setup.cfg), not on PATH: put the
# `morvarid` command line there (the launcher finds node executables via AMENT_PREFIX_PATH).
export PATH="/opt/morvarid_ws/install/morvarid_bringup/lib/morvarid_bringup:${PATH}"
exec "$@"
