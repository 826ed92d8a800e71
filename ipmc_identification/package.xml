<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ipmc_identification</name>
  <version>0.1.0</version>
  <description>Calibration of the IPMC model (Table 2.2) to recordings of a strip and the mismatch diagnosis (which physics the model left out), with the calibrate and diagnose CLIs. Pure: no ROS.</description>
  <maintainer email="maintainers@ipmc-toolkit.org">IPMC toolkit maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ipmc_common</exec_depend>
  <exec_depend>ipmc_recordings</exec_depend>
  <exec_depend>ipmc_sim</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
