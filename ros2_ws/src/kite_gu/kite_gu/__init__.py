"""kite_gu: kite guidance.

``kite_gu.core`` is the ROS-free physics and control core (plain Python + numpy/scipy; a test
enforces that it imports nothing from ROS). ``kite_gu.apps`` holds the executables that
``ros2 run kite_gu <name>`` starts. This module must not import rclpy.
"""
