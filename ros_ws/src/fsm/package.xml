<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>fsm</name>
  <version>0.1.0</version>
  <description>The mission state machine (a pure transition function over nine states) and its knowledge base (SWI-Prolog rules through pyswip) that gate the transitions.</description>
  <maintainer email="dev@navgrasp.invalid">navgrasp developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>navgrasp_common</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>swi-prolog-nox</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
