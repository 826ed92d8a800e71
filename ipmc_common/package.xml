<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ipmc_common</name>
  <version>0.1.0</version>
  <description>What every IPMC node and tool shares: the ConfigError, parameter files (with base files), settings tables and range checks (pure), and the ROS side: node runner, parameter declaration, QoS, message builders.</description>
  <maintainer email="maintainers@ipmc-toolkit.org">IPMC toolkit maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ipmc_interfaces</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-threadpoolctl</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
