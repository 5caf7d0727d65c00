<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>kite_gu</name>
  <version>0.1.0</version>
  <description>
    Kite guidance: a ROS-free physics and control core (kite_gu.core) and the ROS 2 nodes and
    applications around it.
  </description>
  <maintainer email="kite_gu@example.com">kite_gu maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- every module kite_gu imports outside the standard library (tests/apps/test_package.py
       checks the list against the imports); keys from ros/rosdistro rosdep/python.yaml -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- mcap (bag recovery, compare_runs) with its lz4 and zstandard: through mcap-ros2-support -->
  <exec_depend>mcap-ros2-support</exec_depend>
  <!-- cvxpy: the robustness certificate only (kite_gu.apps.certify) -->
  <exec_depend>python3-cvxpy-pip</exec_depend>
  <!-- Dask distributed (the sweep runner of the envelope and the reproduction) has no rosdep
       key: pip install distributed==2026.8.0 (requirements.txt) -->
  <!-- The Foxglove Python SDK (foxglove_bridge) has none either: pip install
       foxglove-sdk==0.30.3 (requirements.txt) -->
  <!-- CMA-ES (kite_gu.optimize) has none either: pip install cma==4.6.0 (requirements.txt) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
