"""The ros2 subset (kite_gu.ros2cli, scripts/bin/ros2) against a live estimator_node."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
import yaml
from rosutil import NodeProcess

pytestmark = [pytest.mark.integration, pytest.mark.slow]  # end-to-end CLI runs, about 1 min

ROOT = Path(__file__).resolve().parents[2]
ROS2 = ROOT / "scripts" / "bin" / "ros2"


def ros2(env: dict, *args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(ROS2), *args],
        env={**env, "KITE_ROS2_SPIN_TIME": "3"},
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def ros2_seen(env: dict, seen, *args: str, tries: int = 5) -> subprocess.CompletedProcess:
    """``ros2 ARGS`` again (each a new participant, which discovers the graph anew within its
    spin time: up to about 3 s here, so a query can miss a node that is up) until ``seen`` of
    its stdout holds, at most ``tries`` times; the last answer."""
    for _ in range(tries):
        r = ros2(env, *args)
        if seen(r.stdout):
            break
    return r


@pytest.fixture(scope="module")
def estimator(tmp_path_factory):
    from rosutil import isolation

    with isolation() as env:
        proc = NodeProcess("estimator_node", [], env)
        # until its endpoints are seen (a node's name can reach the graph before them)
        up = ros2_seen(env, lambda out: "/estimator/estimate" in out, "topic", "list", tries=10)
        assert "/estimator/estimate" in up.stdout, "the estimator's topics never showed"
        yield env
        proc.stop()


def test_node_and_topic_lists(estimator):
    nodes = ros2_seen(estimator, lambda out: "/estimator_node" in out.split(), "node", "list")
    assert "/estimator_node" in nodes.stdout.split()
    want = "/estimator/estimate [sensor_msgs/msg/JointState]"
    lines = ros2_seen(estimator, lambda out: want in out.splitlines(), "topic", "list", "-t")
    assert want in lines.stdout.splitlines()
    info = ros2_seen(
        estimator, lambda out: "Publisher count: 1" in out, "topic", "info", "/estimator/estimate"
    ).stdout
    assert "Type: sensor_msgs/msg/JointState" in info and "Publisher count: 1" in info
    verbose = ros2_seen(
        estimator,
        lambda out: "Node name: estimator_node" in out,
        "topic",
        "info",
        "-v",
        "/estimator/estimate",
    ).stdout
    assert "Node name: estimator_node" in verbose and "Reliability: RELIABLE" in verbose


def test_param_get_set_through_the_nodes_validation(estimator):
    got = ros2(estimator, "param", "get", "/estimator_node", "estimator.c_scale")
    assert got.stdout.strip() == "Double value is: 1.0"
    bad = ros2(estimator, "param", "set", "/estimator_node", "estimator.c_scale", "-1.0")
    assert bad.returncode == 1 and "Setting parameter failed" in bad.stdout
    ok = ros2(estimator, "param", "set", "/estimator_node", "estimator.c_scale", "1.5")
    assert ok.stdout.strip() == "Set parameter successful"
    assert (
        "Double value is: 1.5"
        in ros2(estimator, "param", "get", "estimator_node", "estimator.c_scale").stdout
    )
    names = ros2(estimator, "param", "list", "/estimator_node").stdout.split()
    assert "estimator.sync_timeout_wall" in names and "lockstep" in names
    dump = yaml.safe_load(ros2(estimator, "param", "dump", "/estimator_node").stdout)
    assert dump["/estimator_node"]["ros__parameters"]["estimator.c_scale"] == 1.5


def test_echo_once_and_hz(estimator):
    echo = ros2(estimator, "topic", "echo", "/diagnostics", "--once", "--field", "status")
    assert echo.returncode == 0, echo.stderr
    assert "name: kite_gu/estimator_node" in echo.stdout and echo.stdout.rstrip().endswith("---")
    hz = ros2(estimator, "topic", "hz", "/diagnostics", "--duration", "4.5")
    assert "average rate: " in hz.stdout  # 1 Hz diagnostics
    rate = float(hz.stdout.split("average rate: ")[-1].split()[0])
    assert 0.5 < rate < 2.0


def test_bag_info_run_and_unsupported_verbs(estimator):
    info = ros2(estimator, "bag", "info", str(ROOT / "bags" / "reference" / "bag"))
    assert info.returncode == 0 and "Storage id:        mcap" in info.stdout
    assert "Topic: /gu/drums | Type: sensor_msgs/msg/JointState | Count: " in info.stdout
    run = ros2(estimator, "run", "kite_gu", "bag", "info", str(ROOT / "bags" / "reference" / "bag"))
    assert run.returncode == 0 and "/gu/drums" in run.stdout
    for verb in (("launch", "x"), ("topic", "pub", "/x"), ("service", "list")):
        r = ros2(estimator, *verb)
        assert r.returncode == 2 and "not part of the subset" in r.stderr
    bag = str(ROOT / "bags" / "reference" / "bag")
    play = ros2(estimator, "bag", "play", bag, "--rate", "0", "--topics", "/gu/wind")
    assert play.returncode == 0, play.stderr[-2000:]
    assert "end of bag: published /gu/wind: 639" in play.stderr  # through replay_node
    missing = ros2(estimator, "run", "kite_gu", "no_such_exe")
    assert missing.returncode == 1 and "No executable found" in missing.stderr


def test_env_sh_never_shadows_a_real_ros2(tmp_path):
    real = tmp_path / "bin"
    real.mkdir()
    (real / "ros2").write_text("#!/bin/sh\necho real\n")
    (real / "ros2").chmod(0o755)
    script = f'export PATH="{real}:$PATH"; . "{ROOT}/env.sh"; command -v ros2'
    out = subprocess.run(["bash", "-c", script], capture_output=True, text=True, env=os.environ)
    assert out.stdout.strip() == str(real / "ros2")
    clean = "PATH=/usr/bin:/bin; . " + f'"{ROOT}/env.sh"; command -v ros2'
    out = subprocess.run(["bash", "-c", clean], capture_output=True, text=True)
    assert out.stdout.strip() == str(ROOT / "scripts" / "bin" / "ros2")
