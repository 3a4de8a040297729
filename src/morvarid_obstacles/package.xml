<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>morvarid_obstacles</name>
  <version>0.1.0</version>
  <description>Morvarid obstacle tracking: lidar scans and ultrasonic ranges into tracked obstacles in map (obstacle_node).</description>
  <maintainer email="morvarid-dev@example.org">Morvarid developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>morvarid_common</exec_depend>
  <exec_depend>morvarid_bathy</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>morvarid_sim</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
