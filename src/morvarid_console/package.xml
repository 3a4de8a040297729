<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>morvarid_console</name>
  <version>0.1.0</version>
  <description>Morvarid operator console: the office side of the shore link as a web page (aiohttp, Leaflet).</description>
  <maintainer email="morvarid-dev@example.org">Morvarid developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>morvarid_control</exec_depend>
  <exec_depend>python3-aiohttp</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>morvarid_bringup</test_depend>
  <test_depend>morvarid_common</test_depend>
  <test_depend>rclpy</test_depend>
  <test_depend>std_msgs</test_depend>
  <test_depend>python3-pymap3d</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
