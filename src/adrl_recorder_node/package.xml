<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>adrl_recorder_node</name>
  <version>0.1.0</version>
  <description>Records adrl runs to MCAP in rosbag2's layout and replays them.</description>
  <maintainer email="maintainers@adrl.dev">adrl maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>adrl_interfaces</exec_depend>
  <exec_depend>adrl_ros</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
