"""ROS-free core of the kite ground-unit stack.

Physics, wind, sensors, estimation, guidance, control and reeling laws as plain Python
(numpy/scipy/numba). Nothing here imports rclpy or a ``*_msgs`` package and nothing reads a
clock: time and time steps are arguments. A test (``tests/core/test_core_is_ros_free.py``)
keeps it so.

Conventions are the paper's (Zgraggen, Fagiano, Morari, "Automatic Retraction and Full Cycle
Operation for a Class of Airborne Wind Energy Generators"): ground frame G, local frame L,
azimuth ``phi``, elevation ``theta`` (above the ground), tether length ``r``; SI units and
radians throughout. See ``docs/model.md``.
"""
