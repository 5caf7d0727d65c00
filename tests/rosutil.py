"""Helpers for tests that start real node processes: isolated domain, executables, waiting."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import rclpy
from rclpy.node import Node


def exe(name: str) -> str:
    """Installed console script of the kite_gu package (what ``ros2 run kite_gu name`` runs)."""
    from ament_index_python.packages import get_package_prefix

    path = Path(get_package_prefix("kite_gu")) / "lib" / "kite_gu" / name
    if not path.exists():
        raise FileNotFoundError(f"{path}: not installed; run scripts/setup.sh")
    return str(path)


def isolated_env(domain: int) -> dict[str, str]:
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_DOMAIN_ID"] = str(domain)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def start(name: str, args: list[str], env: dict[str, str]) -> subprocess.Popen:
    return subprocess.Popen(
        [exe(name), "--ros-args", *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def stop(proc: subprocess.Popen, sig: int = signal.SIGINT, timeout: float = 10.0) -> str:
    """Stop a process we started (by its PID) and return its output."""
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    out = proc.stdout.read() if proc.stdout else ""
    return out


def spin_until(node: Node, cond: Callable[[], bool], timeout: float) -> bool:
    """Spin ``node`` until ``cond()`` holds or ``timeout`` [s] of wall time passes."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
        if cond():
            return True
    return cond()


def domain_for(test_name: str) -> int:
    """A domain id per test and process, so parallel runs do not meet."""
    return 1 + (hash((os.getpid(), test_name)) % 100)
