<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>morvarid_bringup</name>
  <version>0.1.0</version>
  <description>Morvarid launcher, profiles, parameters, the morvarid command line and demo.</description>
  <maintainer email="morvarid-dev@example.org">Morvarid developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>morvarid_common</exec_depend>
  <exec_depend>morvarid_model</exec_depend>
  <exec_depend>morvarid_sim</exec_depend>
  <exec_depend>morvarid_drivers</exec_depend>
  <exec_depend>morvarid_ekf</exec_depend>
  <exec_depend>morvarid_guidance</exec_depend>
  <exec_depend>morvarid_control</exec_depend>
  <exec_depend>morvarid_bathy</exec_depend>
  <exec_depend>morvarid_bag</exec_depend>
  <exec_depend>morvarid_report</exec_depend>
  <exec_depend>morvarid_foxglove</exec_depend>
  <exec_depend>morvarid_obstacles</exec_depend>
  <exec_depend>morvarid_campaign</exec_depend>
  <exec_depend>morvarid_ident</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-xdist</test_depend>
  <test_depend>python3-pymap3d</test_depend>
  <test_depend>nav_msgs</test_depend>
  <test_depend>python3-psutil</test_depend>
  <test_depend>python3-setuptools</test_depend>
  <test_depend>python3-colcon-common-extensions</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
