<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>cdpr_model</name>
  <version>0.1.0</version>
  <description>Plain-Python CDPR mechanics library (no ROS): robot files, kinematics, dynamics, tension distribution, elastic cable models, discrete-time control and plant steps, trajectories, metrics.</description>
  <maintainer email="maintainers@cdpr-control.org">CDPR control maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <!-- qpsolvers (and its quadprog/daqp backends): no rosdep key found; pip, pinned in the repository's
       requirements.txt -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
