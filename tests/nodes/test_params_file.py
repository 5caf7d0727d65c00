"""The standard ROS parameter file: the shipped config/kite_gu.params.yaml is up to date, every
node takes it with ``--params-file`` (the node_name and the ``/**`` layouts), and its values
go through the nodes' validation like ``-p``."""

from __future__ import annotations

from pathlib import Path

import pytest
import rclpy
import yaml
from rosutil import isolation

from kite_gu.core.params import SystemParams
from kite_gu.nodes import controller_node, estimator_node, reeling_node, sim_node
from kite_gu.ros import params_file

SHIPPED = Path(__file__).resolve().parents[2] / "ros2_ws/src/kite_gu/config/kite_gu.params.yaml"
CLASSES = {
    "sim_node": sim_node.SimNode,
    "estimator_node": estimator_node.EstimatorNode,
    "controller_node": controller_node.ControllerNode,
    "reeling_node": reeling_node.ReelingNode,
}


def _node(cls, path: Path):
    """The node built with ``--ros-args --params-file path`` (rclpy shut down after)."""
    with isolation():
        rclpy.init(args=["x", "--ros-args", "--params-file", str(path)])
        try:
            node = cls()
            params = node.params
            node.destroy_node()
            return params
        finally:
            rclpy.shutdown()


def test_the_shipped_file_is_up_to_date():
    assert SHIPPED.read_text() == params_file.render(), (
        "config/kite_gu.params.yaml is stale: run `python scripts/ros_params_file.py > "
        "ros2_ws/src/kite_gu/config/kite_gu.params.yaml`"
    )


@pytest.mark.parametrize("name", list(CLASSES))
def test_every_node_takes_the_shipped_file_at_the_defaults(name):
    assert _node(CLASSES[name], SHIPPED) == SystemParams()


def test_a_changed_value_applies_in_both_layouts(tmp_path):
    mine = tmp_path / "mine.yaml"
    mine.write_text(
        yaml.safe_dump({"estimator_node": {"ros__parameters": {"estimator": {"c_scale": 1.5}}}})
    )
    assert _node(estimator_node.EstimatorNode, mine).estimator.c_scale == 1.5
    every = tmp_path / "every.yaml"
    every.write_text(yaml.safe_dump({"/**": {"ros__parameters": {"control": {"theta_ref": 0.9}}}}))
    assert _node(controller_node.ControllerNode, every).control.theta_ref == 0.9
    assert _node(reeling_node.ReelingNode, every).control.theta_ref == 0.9


def test_a_bad_value_in_the_file_is_refused_naming_the_field(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    doc = {"reeling_node": {"ros__parameters": {"control": {"reeling": {"torque_min": 900.0}}}}}
    bad.write_text(yaml.safe_dump(doc))
    with pytest.raises(SystemExit) as exc:
        _node(reeling_node.ReelingNode, bad)
    assert exc.value.code == 2
    assert "control.reeling.torque_min" in capsys.readouterr().err
