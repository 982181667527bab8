<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>perception</name>
  <version>0.1.0</version>
  <description>RGB-D perception core: colour segmentation, back-projection, RANSAC table plane, target and cube poses, Kalman tracking (the node follows in issue 5).</description>
  <maintainer email="dev@navgrasp.invalid">navgrasp developers</maintainer>
  <license>Apache-2.0</license>

  <test_depend>sim_bridge</test_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
