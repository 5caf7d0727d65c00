"""The shipped Foxglove layout (``config/foxglove_layout.json``), built with the Foxglove SDK's
layout types from the topic contract, so its paths follow the topic and joint names.

Panels: a 3D view of ``/viz/markers`` in frame ``gu``; plots of the line angles phi and theta
with theta_ref, of the line force and of the reel speed; the phase over time. Import it in the
Foxglove app (Layouts > Import) and connect to the bridge (ws://127.0.0.1:8765) or open a bag.

``python -m kite_gu.apps.foxglove_layout [--out FILE]`` prints (or writes) the layout.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from kite_gu.ros import interface as itf


def _path(topic: str, field: str, names: tuple[str, ...], joint: str) -> str:
    """A Foxglove message path to ``field[i]`` of the joint ``joint`` of a JointState topic."""
    return f"{topic}.{field}[{names.index(joint)}]"


def layout_json() -> str:
    import foxglove.layouts as fl

    est, ctl = itf.ESTIMATE_NAMES, itf.CONTROLLER_NAMES
    three_d = fl.ThreeDeePanel(
        title="ground unit (frame gu)",
        config=fl.ThreeDeeConfig(
            fixed_frame="gu",
            follow_tf="gu",
            topics={itf.VIZ_MARKERS: fl.BaseRendererRosMarkerTopicSettings(visible=True)},
        ),
    )

    def plot(title: str, series: list[tuple[str, str]], unit: str):
        return fl.PlotPanel(
            title=title,
            config=fl.PlotConfig(
                paths=[fl.PlotSeries(value=v, label=label, enabled=True) for v, label in series],
                show_legend=True,
                y_axis_label=unit,
            ),
        )

    angles = plot(
        "line angles",
        [
            (_path(itf.ESTIMATE, "position", est, "azimuth"), "phi"),
            (_path(itf.ESTIMATE, "position", est, "elevation"), "theta"),
            (_path(itf.CONTROLLER_STATE, "position", ctl, "theta_ref"), "theta_ref"),
        ],
        "rad",
    )
    force = plot(
        "line force",
        [(_path(itf.DRUMS, "effort", itf.DRUM_NAMES, "main"), "main drum (load cell)")],
        "N",
    )
    speed = plot(
        "reel speed",
        [(_path(itf.DRUMS, "velocity", itf.DRUM_NAMES, "main"), "main drum (> 0 paying out)")],
        "m/s",
    )
    phase = fl.StateTransitionsPanel(
        title="phase",
        config=fl.StateTransitionsConfig(
            paths=[fl.StateTransitionsSeries(value=f"{itf.PHASE}.data", label="phase")]
        ),
    )
    column = fl.SplitContainer(
        direction="column",
        items=[fl.SplitItem(content=p) for p in (angles, force, speed, phase)],
    )
    content = fl.SplitContainer(
        direction="row",
        items=[
            fl.SplitItem(proportion=3, content=three_d),
            fl.SplitItem(proportion=2, content=column),
        ],
    )
    return fl.Layout(content=content).to_json()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="foxglove_layout", description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, help="write the layout here (default: stdout)")
    args = ap.parse_args(argv)
    text = layout_json()
    if args.out is None:
        sys.stdout.write(text + "\n")
    else:
        args.out.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
