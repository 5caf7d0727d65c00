from glob import glob

from setuptools import find_packages, setup

package_name = "kite_gu"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        (
            "share/" + package_name + "/config",
            glob("config/*.yaml") + glob("config/*.json") + glob("config/*.xml"),
        ),
        ("share/" + package_name + "/config/scenarios", glob("config/scenarios/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="kite_gu maintainers",
    maintainer_email="kite_gu@example.com",
    description="Kite guidance: ROS-free physics/control core and ROS 2 nodes around it.",
    license="Apache-2.0",
    # setuptools >= 72 ignores tests_require; colcon reads the 'test' extra.
    extras_require={"test": ["pytest"]},
    entry_points={
        "console_scripts": [
            "cycles = kite_gu.apps.cycles:main",
            "open_loop = kite_gu.apps.open_loop:main",
            "reproduce = kite_gu.apps.reproduce:main",
            "sim_node = kite_gu.nodes.sim_node:main",
            "estimator_node = kite_gu.nodes.estimator_node:main",
            "controller_node = kite_gu.nodes.controller_node:main",
            "reeling_node = kite_gu.nodes.reeling_node:main",
            "recorder_node = kite_gu.nodes.recorder_node:main",
            "replay_node = kite_gu.nodes.replay_node:main",
            "viz_node = kite_gu.nodes.viz_node:main",
            "foxglove_bridge = kite_gu.nodes.foxglove_bridge:main",
            "foxglove_layout = kite_gu.apps.foxglove_layout:main",
            "bag_metrics = kite_gu.apps.bag_metrics:main",
            "analyze = kite_gu.apps.analyze:main",
            "envelope = kite_gu.apps.envelope:main",
            "optimize = kite_gu.apps.optimize:main",
            "certify = kite_gu.apps.certify:main",
            "compare_runs = kite_gu.apps.compare_runs:main",
            "container = kite_gu.apps.container:main",
            "replay_check = kite_gu.apps.replay_check:main",
            "run_params = kite_gu.apps.run_params:main",
            "soak_report = kite_gu.apps.soak_report:main",
            "bag = kite_gu.bag:main",
            "full_cycle = kite_gu.graph.full_cycle:main",
            "replay = kite_gu.graph.replay:main",
            "soak = kite_gu.graph.soak:main",
            "netns_split = kite_gu.graph.netns_split:main",
            "monitor = kite_gu.graph.monitor:main",
            "observe = kite_gu.graph.observe:main",
        ],
    },
)
