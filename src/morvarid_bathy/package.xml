<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>morvarid_bathy</name>
  <version>0.1.0</version>
  <description>Morvarid survey product: georeferenced soundings, uncertainty (IHO S-44), quality flags, depth grids and their files (pure numpy core).</description>
  <maintainer email="morvarid-dev@example.org">Morvarid developers</maintainer>
  <license>Apache-2.0</license>

  <!-- gsw (TEOS-10 sound speed) is imported too; rosdep has no key for it, so it is
       not named here: docker/Dockerfile pip-installs it (see
       morvarid_bringup/test/data/rosdep_keys.yaml, no_rosdep_key) -->
  <exec_depend>morvarid_common</exec_depend>
  <exec_depend>morvarid_model</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-pyproj</exec_depend>
  <exec_depend>python3-rasterio</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>morvarid_sim</test_depend>
  <test_depend>morvarid_drivers</test_depend>
  <test_depend>morvarid_control</test_depend>
  <test_depend>diagnostic_msgs</test_depend>
  <test_depend>geometry_msgs</test_depend>
  <test_depend>rosgraph_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
