#!/usr/bin/env python3
"""Write the nodes' standard ROS parameter file (ros2_ws/src/kite_gu/config/kite_gu.params.yaml).

`python scripts/ros_params_file.py > ros2_ws/src/kite_gu/config/kite_gu.params.yaml`; a test
checks the file is up to date (kite_gu.ros.params_file).
"""

from kite_gu.ros.params_file import render

if __name__ == "__main__":
    print(render(), end="")
