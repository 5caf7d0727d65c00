"""The shipped Foxglove layout: up to date with its generator, and its panels point at the
topics and joints the graph publishes."""

from __future__ import annotations

import json
import re
from pathlib import Path

from kite_gu.apps import foxglove_layout
from kite_gu.ros import interface as itf

SHIPPED = Path(__file__).resolve().parents[2] / "ros2_ws/src/kite_gu/config/foxglove_layout.json"


def _panels(node):
    if node.get("type") == "panel":
        yield node
    for item in node.get("items", []):
        yield from _panels(item["content"])


def test_the_shipped_layout_is_up_to_date():
    assert SHIPPED.read_text() == foxglove_layout.layout_json() + "\n", (
        "regenerate: python -m kite_gu.apps.foxglove_layout --out "
        "ros2_ws/src/kite_gu/config/foxglove_layout.json"
    )


def test_the_panels_show_the_markers_and_the_named_joints():
    doc = json.loads(SHIPPED.read_text())
    panels = list(_panels(doc["content"]))
    kinds = [p["panelType"] for p in panels]
    assert kinds.count("ThreeDee") == 1 and kinds.count("Plot") == 3
    assert "StateTransitions" in kinds
    three_d = panels[kinds.index("ThreeDee")]["config"]
    assert three_d["fixedFrame"] == "gu" and itf.VIZ_MARKERS in three_d["topics"]
    values = {
        s["label"]: s["value"]
        for p in panels
        if p["panelType"] in ("Plot", "StateTransitions")
        for s in p["config"]["paths"]
    }
    tables = {
        itf.ESTIMATE: itf.ESTIMATE_NAMES,
        itf.CONTROLLER_STATE: itf.CONTROLLER_NAMES,
        itf.DRUMS: itf.DRUM_NAMES,
    }
    joint = {"phi": "azimuth", "theta": "elevation", "theta_ref": "theta_ref"}
    for label, value in values.items():
        m = re.fullmatch(r"(/[\w/]+)\.(\w+)(?:\[(\d+)\])?", value)
        assert m, value
        topic, _, index = m.groups()
        if index is not None:
            names = tables[topic]
            assert int(index) < len(names), value
            if label in joint:
                assert names[int(index)] == joint[label], (label, value)
            else:
                assert names[int(index)] == "main", (label, value)
    assert values["phase"] == f"{itf.PHASE}.data"
