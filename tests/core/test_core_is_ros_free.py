"""kite_gu.core must stay free of ROS.

The core (physics, control, estimation) is plain Python + numpy/scipy so that it can be tested,
profiled and reused without a ROS install. Two checks:

* static: no ``.py`` file under kite_gu/core imports rclpy, rosidl*, or a ``*_msgs`` / ``*_srvs``
  package (found with ``ast``, so it names the file and line);
* dynamic: importing every core module in a fresh interpreter leaves such modules out of
  ``sys.modules`` (this also catches an indirect import through another module).
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest


def is_ros_module(name: str) -> bool:
    """True for rclpy(.*), rosidl*(.*) and any module whose top-level name ends in _msgs/_srvs."""
    top = name.split(".", 1)[0]
    return (
        top == "rclpy" or top.startswith("rosidl") or top.endswith("_msgs") or top.endswith("_srvs")
    )


def find_ros_imports(source: str, filename: str = "<string>") -> list[tuple[int, str]]:
    """(line, module) of each ROS import in ``source``."""
    found: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(source, filename=filename)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names if is_ros_module(a.name)]
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0 and node.module and is_ros_module(node.module):
                found.append((node.lineno, node.module))
        elif (
            # importlib.import_module("rclpy") / __import__("rclpy") with a literal name
            isinstance(node, ast.Call)
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
            and (
                (isinstance(node.func, ast.Name) and node.func.id == "__import__")
                or (isinstance(node.func, ast.Attribute) and node.func.attr == "import_module")
            )
            and is_ros_module(node.args[0].value)
        ):
            found.append((node.lineno, node.args[0].value))
    return sorted(found)


@pytest.fixture(scope="module")
def core_dir() -> Path:
    try:
        import kite_gu.core
    except ImportError as exc:
        pytest.fail(
            f"cannot import kite_gu.core ({exc}): the ROS-free core package "
            "ros2_ws/src/kite_gu/kite_gu/core/ is missing or broken"
        )
    return Path(kite_gu.core.__file__).parent


def core_files(core_dir: Path) -> list[Path]:
    return sorted(p for p in core_dir.rglob("*.py") if "__pycache__" not in p.parts)


def core_modules(core_dir: Path) -> list[str]:
    modules = []
    for path in core_files(core_dir):
        parts = list(path.relative_to(core_dir).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        modules.append(".".join(["kite_gu", "core", *parts]))
    return modules


def test_scanner_flags_ros_imports() -> None:
    """Self-check: the scanner does catch ROS imports (so the test below can fail)."""
    source = (
        "import numpy as np\n"
        "import rclpy\n"
        "from std_msgs.msg import String\n"
        "from . import frames\n"
        "import rclpy.node, scipy\n"
        "from rosidl_runtime_py import message_to_ordereddict\n"
        "from std_srvs.srv import Trigger\n"
        "import importlib\n"
        "m = importlib.import_module('sensor_msgs.msg')\n"
    )
    assert find_ros_imports(source) == [
        (2, "rclpy"),
        (3, "std_msgs.msg"),
        (5, "rclpy.node"),
        (6, "rosidl_runtime_py"),
        (7, "std_srvs.srv"),
        (9, "sensor_msgs.msg"),
    ]
    assert find_ros_imports("import numpy\nfrom scipy import linalg\nimport yaml\n") == []


def test_core_sources_import_no_ros(core_dir: Path) -> None:
    files = core_files(core_dir)
    assert files, f"no .py files under {core_dir}"
    offences = []
    for path in files:
        shown = path.resolve()  # the source file, not the symlink in ros2_ws/build
        for line, module in find_ros_imports(path.read_text(encoding="utf-8"), str(shown)):
            offences.append(f"{shown}:{line}: imports {module}")
    assert not offences, "kite_gu.core must not import ROS:\n" + "\n".join(offences)


def test_importing_core_loads_no_ros(core_dir: Path) -> None:
    modules = core_modules(core_dir)
    code = (
        "import importlib, json, sys\n"
        f"for m in {modules!r}:\n"
        "    importlib.import_module(m)\n"
        "print(json.dumps(sorted(sys.modules)))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f"importing kite_gu.core modules failed:\n{proc.stderr}"
    loaded = json.loads(proc.stdout.strip().splitlines()[-1])
    ros = [m for m in loaded if is_ros_module(m)]
    assert "rclpy" not in loaded, f"importing kite_gu.core loaded rclpy: {ros}"
    assert not ros, f"importing kite_gu.core loaded ROS modules: {ros}"
