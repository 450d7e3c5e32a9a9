<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>binform_agent</name>
  <version>0.1.0</version>
  <description>One agent of a binary-information formation: the sign formation law, velocity and disturbance internal models, the Sec. 5 observer (Jafarian and De Persis), and the agent node.</description>
  <maintainer email="binform@example.org">binform developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>binform_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
