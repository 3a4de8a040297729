<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>morvarid_campaign</name>
  <version>0.1.0</version>
  <description>Morvarid campaigns: Monte Carlo sweeps of the simulated closed loop and batches of bag jobs, on a local process pool or Ray (morvarid campaign).</description>
  <maintainer email="morvarid-dev@example.org">Morvarid developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>morvarid_common</exec_depend>
  <exec_depend>morvarid_ekf</exec_depend>
  <exec_depend>morvarid_guidance</exec_depend>
  <exec_depend>morvarid_ident</exec_depend>
  <exec_depend>morvarid_model</exec_depend>
  <exec_depend>morvarid_report</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- pyarrow (the Parquet table) and ray (the Ray backend) are imported too; rosdep has no key
       for either, so they are pip-installed (requirements.lock; docker/Dockerfile's
       MORVARID_PIP_PACKAGES; test/data/rosdep_keys.yaml no_rosdep_key) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
