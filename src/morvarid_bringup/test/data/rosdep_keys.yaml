# The dependency names a package.xml of this workspace may use, each one looked up by
# hand in the rosdep database and the ROS 2 Jazzy distribution file (ros/rosdistro), so
# that `rosdep install --from-paths src --ignore-src` in docker/Dockerfile can resolve
# every one of them on Ubuntu 24.04 (noble). Read by test_bringup_layout.py.
#
# To add a dependency: find its rule in rosdep/python.yaml (or base.yaml) of
# ros/rosdistro, check that it resolves for ubuntu noble (a rule with `'*': ...` and no
# `noble: null`, or a plain list), and add it here with the file, the noble resolution
# and the Python import names it provides.

sources:
  rosdep/python.yaml:
    repository: ros/rosdistro
    read_at: >-
      e2c2ca1619484ae9db414eb2e18c6f14625cd1db of the mirror 747309172a-cpu/rosdistro (a
      2025 state of ros/rosdistro master: it has noble rules and the python3-mcp-pip key
      of May 2025); the keys below that also exist in the older
      ros/rosdistro@000730dc5f916eb05b15d3f183bd1c17bf1b4722 resolve the same for ubuntu
      there.
  jazzy/distribution.yaml:
    repository: ros/rosdistro
    read_at: 0006cdad667d515a8328dae16964acbaf8fe1ad7

# rosdep keys. `noble` is what rosdep installs on Ubuntu 24.04: `apt:` Debian packages,
# `pip:` PyPI distributions (rosdep's pip installer; the Dockerfile installs these
# itself, pinned to requirements.lock, see MORVARID_PIP_PACKAGES there).
rosdep_keys:
  python3-numpy:
    file: rosdep/python.yaml
    rule: "ubuntu: [python3-numpy]"
    noble: {apt: [python3-numpy]}
    imports: [numpy]
  python3-scipy:
    file: rosdep/python.yaml
    rule: "ubuntu: [python3-scipy]"
    noble: {apt: [python3-scipy]}
    imports: [scipy]
  python3-numba:
    file: rosdep/python.yaml
    rule: "debian: [python3-numba], ubuntu: [python3-numba]"
    noble: {apt: [python3-numba]}
    imports: [numba]
  python3-serial:
    file: rosdep/python.yaml
    rule: "ubuntu: [python3-serial]"
    noble: {apt: [python3-serial]}
    imports: [serial]
  python3-pynmea2:
    file: rosdep/python.yaml
    rule: "debian: [python3-nmea2], ubuntu: [python3-nmea2], fedora: pip [pynmea2]"
    noble: {apt: [python3-nmea2]}
    imports: [pynmea2]
  python3-pymap3d:
    file: rosdep/python.yaml
    rule: "ubuntu: {'*': [python3-pymap3d], bionic: null, focal: null}"
    noble: {apt: [python3-pymap3d]}
    imports: [pymap3d]
    note: >-
      added by ros/rosdistro#36164 (2023-02). The older key pymap3d-pip is null for
      ubuntu '*' (only bionic/focal resolve), so it must not be used.
  python3-pyproj:
    file: rosdep/python.yaml
    rule: "debian: [python3-pyproj], ubuntu: [python3-pyproj]"
    noble: {apt: [python3-pyproj]}
    imports: [pyproj]
  python3-rasterio:
    file: rosdep/python.yaml
    rule: "debian: [python3-rasterio], ubuntu: [python3-rasterio], osx: pip packages [rasterio]"
    noble: {apt: [python3-rasterio]}
    imports: [rasterio]
    note: >-
      apt's rasterio uses the system GDAL, which has the BAG driver when built with
      HDF5 (Debian/Ubuntu's is); morvarid_bathy checks for the driver and says so.
  python3-yaml:
    file: rosdep/python.yaml
    rule: "ubuntu: [python3-yaml]"
    noble: {apt: [python3-yaml]}
    imports: [yaml]
  python3-psutil:
    file: rosdep/python.yaml
    rule: "ubuntu: [python3-psutil]"
    noble: {apt: [python3-psutil]}
    imports: [psutil]
  python3-matplotlib:
    file: rosdep/python.yaml
    rule: "ubuntu: [python3-matplotlib]"
    noble: {apt: [python3-matplotlib]}
    imports: [matplotlib, mpl_toolkits]
  python3-aiohttp:
    file: rosdep/python.yaml
    rule: "debian: [python3-aiohttp], ubuntu: [python3-aiohttp]"
    noble: {apt: [python3-aiohttp]}
    imports: [aiohttp]
    note: read in ros/rosdistro@000730dc5f916eb05b15d3f183bd1c17bf1b4722 (morvarid_console)
  python3-pytest:
    file: rosdep/python.yaml
    rule: "ubuntu: [python3-pytest]"
    noble: {apt: [python3-pytest]}
    imports: [pytest, _pytest]
  python3-pytest-timeout:
    file: rosdep/python.yaml
    rule: "ubuntu: [python3-pytest-timeout]"
    noble: {apt: [python3-pytest-timeout]}
    imports: [pytest_timeout]
  python3-pytest-xdist:
    file: rosdep/python.yaml
    rule: "ubuntu: [python3-pytest-xdist]"
    noble: {apt: [python3-pytest-xdist]}
    imports: [xdist]
  python3-setuptools:
    file: rosdep/python.yaml
    rule: "ubuntu: [python3-setuptools]"
    noble: {apt: [python3-setuptools]}
    imports: [setuptools, pkg_resources]
  python3-colcon-common-extensions:
    file: rosdep/python.yaml
    rule: "ubuntu: [python3-colcon-common-extensions]"
    noble: {apt: [python3-colcon-common-extensions]}
    imports: [colcon_core]
  python3-hypothesis:
    file: rosdep/python.yaml
    rule: "ubuntu: [python3-hypothesis]"
    noble: {apt: [python3-hypothesis]}
    imports: [hypothesis]
  python3-rosbags-pip:
    file: rosdep/python.yaml
    rule: "ubuntu: pip packages [rosbags]"
    noble: {pip: [rosbags]}
    imports: [rosbags]
    note: added by ros/rosdistro#37795 (2023-06); there is no apt rule for rosbags.
  mcap-ros2-support:
    file: rosdep/python.yaml
    rule: "ubuntu: pip packages [mcap-ros2-support]"
    noble: {pip: [mcap-ros2-support, mcap]}
    imports: [mcap_ros2, mcap]
    note: >-
      added by ros/rosdistro#36081 (2023-02). rosdep has no key for the `mcap` library
      alone (no python3-mcap or python3-mcap-pip in python.yaml); mcap-ros2-support
      requires it (Requires-Dist: mcap>=1.6.0), so this key brings both, and the
      Dockerfile pins both.
  python3-filterpy-pip:
    file: rosdep/python.yaml
    rule: "'*': pip packages [filterpy]  (an OS-level wildcard rule: needs a current rosdep)"
    noble: {pip: [filterpy]}
    imports: [filterpy]

# Python dependencies rosdep has no key for (looked for in rosdep/python.yaml at the
# read_at commit above). A package.xml cannot name them (rosdep install would stop at
# an unknown key), so they are listed here with the imports they provide, and
# docker/Dockerfile pip-installs them pinned to requirements.lock
# (MORVARID_PIP_PACKAGES); test_bringup_layout checks both.
no_rosdep_key:
  gsw:
    pip: [gsw]
    imports: [gsw]
    used_by: [morvarid_bathy]
    looked_for: >-
      no python3-gsw or python3-gsw-pip rule in rosdep/python.yaml; Debian and Ubuntu
      package it as python3-gsw, so a rosdistro pull request could add the key.
  pyarrow:
    pip: [pyarrow]
    imports: [pyarrow]
    used_by: [morvarid_campaign]
    looked_for: >-
      no python3-pyarrow or python3-pyarrow-pip rule in rosdep/python.yaml
      (ros/rosdistro@000730dc5f916eb05b15d3f183bd1c17bf1b4722: python3-py3exiv2-pip is
      followed by python3-pyassimp); Debian packages it as python3-pyarrow.
  ray:
    pip: [ray]
    imports: [ray]
    used_by: [morvarid_campaign]
    looked_for: >-
      no python3-ray or python3-ray-pip rule in rosdep/python.yaml (same state:
      python3-rafcon-pip is followed by python3-rdflib); ray is on PyPI only.
  playwright:
    pip: [playwright]
    imports: [playwright]
    used_by: [morvarid_console]
    looked_for: >-
      not looked up in rosdep/python.yaml when it was added (the console's browser tests
      only; it drives Debian's chromium, never a browser it downloads).
  foxglove-sdk:
    pip: [foxglove-sdk]
    imports: [foxglove]
    used_by: [morvarid_foxglove]
    looked_for: >-
      not looked up in rosdep/python.yaml when it was added (2026-12-22); the SDK ships
      only on PyPI (an abi3 manylinux wheel), and foxglove_bridge, the ROS package built
      on it, is C++.
  protobuf:
    pip: [protobuf]
    imports: [google]
    used_by: [morvarid_foxglove]
    looked_for: >-
      not looked up in rosdep/python.yaml when it was added (2026-12-22); Debian has
      python3-protobuf, so a verified python3-protobuf key may replace this entry
      (morvarid_foxglove's tests decode the SDK's protobuf messages with it).

# ROS 2 Jazzy packages released in jazzy/distribution.yaml: rosdep resolves them to
# ros-jazzy-<name with dashes>. The PyPI wheels this venv uses provide the same ones.
ros_packages:
  rclpy: {repository: rclpy, version: 7.1.6-1}
  ament_index_python: {repository: ament_index, version: 1.8.1-1}
  std_msgs: {repository: common_interfaces, version: 5.3.6-1}
  std_srvs: {repository: common_interfaces, version: 5.3.6-1}
  sensor_msgs: {repository: common_interfaces, version: 5.3.6-1}
  nav_msgs: {repository: common_interfaces, version: 5.3.6-1}
  geometry_msgs: {repository: common_interfaces, version: 5.3.6-1}
  diagnostic_msgs: {repository: common_interfaces, version: 5.3.6-1}
  visualization_msgs: {repository: common_interfaces, version: 5.3.6-1}
  shape_msgs: {repository: common_interfaces, version: 5.3.6-1}
  trajectory_msgs: {repository: common_interfaces, version: 5.3.6-1}
  rcl_interfaces: {repository: rcl_interfaces, version: 2.0.3-1}
  builtin_interfaces: {repository: rcl_interfaces, version: 2.0.3-1}
  rosgraph_msgs: {repository: rcl_interfaces, version: 2.0.3-1}
  action_msgs: {repository: rcl_interfaces, version: 2.0.3-1}
  lifecycle_msgs: {repository: rcl_interfaces, version: 2.0.3-1}

# Looked for and not usable, so that nobody adds them back.
not_usable:
  python3-mcap: not in rosdep/python.yaml
  python3-mcap-pip: >-
    not in rosdep/python.yaml (proposed in ros/rosdistro#46833, where review pointed to
    the existing mcap key instead)
  pymap3d-pip: "resolves to nothing on noble (ubuntu '*': null); use python3-pymap3d"
  python3-pynmea2-pip: not in rosdep/python.yaml; use python3-pynmea2 (apt python3-nmea2)
  python3-rosbags: not in rosdep/python.yaml; use python3-rosbags-pip
  python3-filterpy: not in rosdep/python.yaml; use python3-filterpy-pip
