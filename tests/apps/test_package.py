"""The package's metadata: package.xml names every run dependency the code imports (so
``rosdep install`` on a full ROS 2 install leaves no ImportError), and every executable a
user runs has a console script in ``lib/kite_gu`` (``ros2 run kite_gu NAME``)."""

from __future__ import annotations

import ast
import importlib
import re
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[2] / "ros2_ws" / "src" / "kite_gu"

#: top-level import name -> the rosdep key that provides it (None: documented pip-only)
KEYS = {
    "rclpy": "rclpy",
    "ament_index_python": "ament_index_python",
    "builtin_interfaces": "builtin_interfaces",
    "rcl_interfaces": "rcl_interfaces",
    "std_msgs": "std_msgs",
    "sensor_msgs": "sensor_msgs",
    "geometry_msgs": "geometry_msgs",
    "nav_msgs": "nav_msgs",
    "diagnostic_msgs": "diagnostic_msgs",
    "rosgraph_msgs": "rosgraph_msgs",
    "visualization_msgs": "visualization_msgs",
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "numba": "python3-numba",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "rosbags": "python3-rosbags-pip",
    "mcap": "mcap-ros2-support",
    "zstandard": "mcap-ros2-support",  # mcap's own dependencies
    "lz4": "mcap-ros2-support",
    "backports": "mcap-ros2-support",  # backports.zstd, tried before zstandard
    "cvxpy": "python3-cvxpy-pip",
    "distributed": None,  # no rosdep key: requirements.txt, named in package.xml
    "dask": None,  # distributed's own dependency, pinned to its release (requirements.txt)
    "foxglove": None,  # foxglove-sdk: the same
    "cma": None,  # the same
    "compression": None,  # compression.zstd: the standard library from Python 3.14
}


def _imports() -> set[str]:
    names: set[str] = set()
    for path in (PKG / "kite_gu").rglob("*.py"):
        tree = ast.parse(path.read_text(), str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return {n for n in names if n not in sys.stdlib_module_names and n != "kite_gu"}


def test_every_imported_module_has_its_run_dependency_in_package_xml():
    imported = _imports()
    unknown = imported - set(KEYS)
    assert not unknown, f"imports without a rosdep key in this table: {sorted(unknown)}"
    xml = (PKG / "package.xml").read_text()
    declared = set(re.findall(r"<exec_depend>([^<]+)</exec_depend>", xml))
    missing = {KEYS[n] for n in imported if KEYS[n] is not None} - declared
    assert not missing, f"package.xml lacks <exec_depend> {sorted(missing)}"
    assert "distributed" in xml and "foxglove-sdk" in xml  # the pip-only ones are named there


def _console_scripts() -> dict[str, str]:
    text = (PKG / "setup.py").read_text()
    return dict(re.findall(r'"(\w+) = ([\w.]+:\w+)"', text))


@pytest.mark.parametrize(
    "name",
    [
        "monitor",
        "bag",
        "container",
        "replay_check",
        "compare_runs",
        "full_cycle",
        "replay",
        "soak",
        "observe",
        "sim_node",
        "recorder_node",
        "replay_node",
    ],
)
def test_the_executables_users_run_have_console_scripts(name):
    target = _console_scripts()[name]
    module, func = target.split(":")
    assert callable(getattr(importlib.import_module(module), func))


def test_every_console_script_is_installed_in_lib_kite_gu():
    from ament_index_python.packages import get_package_prefix

    lib = Path(get_package_prefix("kite_gu")) / "lib" / "kite_gu"
    for name, target in _console_scripts().items():
        module, func = target.split(":")
        assert callable(getattr(importlib.import_module(module), func)), target
        assert (lib / name).exists(), f"{lib / name} missing: colcon build"
