<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>binform_common</name>
  <version>0.1.0</version>
  <description>What every binform node shares: topic names, QoS, simulation-time stamps, CDR codecs of the few message types on the lockstep path, and the lockstep node helpers.</description>
  <maintainer email="binform@example.org">binform developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
