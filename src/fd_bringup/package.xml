<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>fd_bringup</name>
  <version>0.1.0</version>
  <description>Bring-up of the fd graph: lockstep master, composed container, recorder, replay, analysis, studies.</description>
  <maintainer email="fd-maintainers@example.org">fd maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>fd_msgs</exec_depend>
  <exec_depend>fd_common</exec_depend>
  <exec_depend>fd_road</exec_depend>
  <exec_depend>fd_plant</exec_depend>
  <exec_depend>fd_drive</exec_depend>
  <exec_depend>fd_controller</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- optional: the compiled kernels; without it the same code runs as plain Python -->
  <exec_depend>python3-numba</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
