# Morvarid onboard software on the official ROS 2 Jazzy image (Ubuntu 24.04, apt ROS).
#
# Build from the repository root (the context must contain src/):
#   docker build -f docker/Dockerfile -t morvarid:jazzy .
# Run: see docker/README.md. By default the container runs `morvarid launch boat`.
#
# Dependencies come from the package.xml files through rosdep. The rosdep keys that
# resolve to pip (not apt) are installed here by pip instead, pinned to the versions in
# requirements.lock, with apt's numpy, scipy and matplotlib held fixed so pip never
# shadows them. src/morvarid_bringup/test/test_bringup_layout.py checks that the two
# lists below cover every pip-resolved key the package.xml files declare and that the
# pins equal requirements.lock. No Docker engine ran this file where it was written.
FROM ros:jazzy-ros-base

SHELL ["/bin/bash", "-o", "pipefail", "-c"]

# Ubuntu 24.04's Python is "externally managed" (PEP 668): rosdep's own documentation
# for this case is to allow pip system installs in a container.
ENV DEBIAN_FRONTEND=noninteractive \
    PIP_BREAK_SYSTEM_PACKAGES=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

# rosdep keys that resolve to pip packages, and those packages pinned to requirements.lock.
ARG MORVARID_PIP_KEYS="python3-rosbags-pip mcap-ros2-support"
# gsw (TEOS-10, morvarid_bathy) has no rosdep key at all (test/data/rosdep_keys.yaml
# no_rosdep_key): it is installed here only, as are playwright (the console's browser tests),
# foxglove-sdk and protobuf (morvarid_foxglove), pyarrow and ray (morvarid_campaign).
ARG MORVARID_PIP_PACKAGES="rosbags==0.11.9 mcap==1.6.0 mcap-ros2-support==0.6.0 gsw==3.6.23 playwright==1.65.2 foxglove-sdk==0.30.3 protobuf==7.37.1 pyarrow==26.0.1 ray==2.61.0"

WORKDIR /opt/morvarid_ws
COPY src/ src/

# apt side: every rosdep key except the pip ones (a current rosdep is needed for the
# OS-level wildcard rules some keys use, hence the upgrade).
RUN apt-get update \
    && apt-get install -y --no-install-recommends python3-rosdep python3-pip \
    && rosdep update --rosdistro "$ROS_DISTRO" \
    && rosdep install --from-paths src --ignore-src --rosdistro "$ROS_DISTRO" -y \
        --skip-keys "$MORVARID_PIP_KEYS" \
    && rm -rf /var/lib/apt/lists/*

# pip side, then rosdep must find every key (pip ones included) satisfied.
RUN { python3 -m pip list --format=freeze | grep -iE '^(numpy|scipy|matplotlib)==' || true; } \
        > /tmp/apt-held.txt \
    && python3 -m pip install --constraint /tmp/apt-held.txt $MORVARID_PIP_PACKAGES \
    && rosdep check --from-paths src --ignore-src --rosdistro "$ROS_DISTRO" \
    && rm /tmp/apt-held.txt

# Plain (not --symlink-install) build: install/<pkg>/lib/<pkg>/<executable> and
# install/<pkg>/share/<pkg>/{package.xml,config,profiles}.
RUN source "/opt/ros/$ROS_DISTRO/setup.bash" \
    && colcon build --event-handlers console_cohesion+ \
    && rm -rf build log

COPY docker/morvarid_entrypoint.sh /morvarid_entrypoint.sh
RUN chmod 0755 /morvarid_entrypoint.sh

# Runs (logs, parameters actually used, bags) go under /data/runs: mount a host dir there.
WORKDIR /data
# The launcher stops its nodes SIGINT first, then SIGTERM, then SIGKILL.
STOPSIGNAL SIGINT
ENTRYPOINT ["/morvarid_entrypoint.sh"]
CMD ["morvarid", "launch", "boat"]
