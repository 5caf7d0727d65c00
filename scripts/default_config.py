#!/usr/bin/env python3
"""Write the packaged default parameter file (ros2_ws/src/kite_gu/config/system.yaml).

`python scripts/default_config.py > ros2_ws/src/kite_gu/config/system.yaml`; a test checks the
file loads to the defaults.
"""

import yaml

from kite_gu.core.params import SystemParams, to_mapping

HEADER = """\
# Every parameter of the simulated ground unit, wing, wind, sensors, estimator and controllers
# at its default value (the paper's tables where it gives one). SI units and radians;
# docs/parameters.md lists unit, range and source of each. Copy this file and keep only what you
# change: missing keys keep their defaults, unknown keys are refused.
"""

if __name__ == "__main__":
    body = yaml.safe_dump(
        to_mapping(SystemParams()), sort_keys=False, default_flow_style=None, width=100
    )
    print(HEADER + body, end="")
