<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>morvarid_foxglove</name>
  <version>0.1.0</version>
  <description>Morvarid's live graph for Foxglove / Lichtblick: fix, plan, track, scene (Foxglove SDK, read-only, loopback).</description>
  <maintainer email="morvarid-dev@example.org">Morvarid developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>morvarid_common</exec_depend>
  <exec_depend>morvarid_control</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <!-- foxglove-sdk, and protobuf for the tests, from PyPI: no rosdep key
       (src/morvarid_bringup/test/data/rosdep_keys.yaml, no_rosdep_key) -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-aiohttp</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
