<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ipmc_sim</name>
  <version>0.1.0</version>
  <description>Scalable gray-box electromechanical IPMC model (circuit, coupling, segmented beam), its CLIs, the plant simulator node and the rig board's emulator.</description>
  <maintainer email="maintainers@ipmc-toolkit.org">IPMC toolkit maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ipmc_common</exec_depend>
  <exec_depend>ipmc_interfaces</exec_depend>
  <exec_depend>ipmc_driver</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
