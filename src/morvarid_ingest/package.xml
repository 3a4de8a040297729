<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>morvarid_ingest</name>
  <version>0.1.0</version>
  <description>Field recordings in: raw NMEA 0183 logs and other boats' ROS 2 bags turned into bags the Morvarid graph replays, reports and maps (no rclpy).</description>
  <maintainer email="morvarid-dev@example.org">Morvarid developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>morvarid_common</exec_depend>
  <exec_depend>morvarid_drivers</exec_depend>
  <exec_depend>morvarid_bag</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-pynmea2</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>morvarid_bathy</test_depend>
  <test_depend>morvarid_report</test_depend>
  <test_depend>morvarid_bringup</test_depend>
  <test_depend>python3-pynmea2</test_depend>
  <test_depend>geometry_msgs</test_depend>
  <test_depend>sensor_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
