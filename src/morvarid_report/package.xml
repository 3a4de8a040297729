<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>morvarid_report</name>
  <version>0.1.0</version>
  <description>Morvarid reports of bags: per-line cross-track statistics, plots and the bathymetric products (morvarid report, morvarid bathy).</description>
  <maintainer email="morvarid-dev@example.org">Morvarid developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>morvarid_common</exec_depend>
  <exec_depend>morvarid_bag</exec_depend>
  <exec_depend>morvarid_bathy</exec_depend>
  <exec_depend>morvarid_drivers</exec_depend>
  <exec_depend>morvarid_guidance</exec_depend>
  <exec_depend>morvarid_model</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>nav_msgs</test_depend>
  <test_depend>rclpy</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
