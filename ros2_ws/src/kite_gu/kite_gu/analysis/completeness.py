"""Whether a lockstep bag holds every message of its run: nothing lost, nothing repeated.

Steps: in lockstep every step ``t_k`` of ``/sim/state`` must have exactly one message stamped
``t_k`` on each of :data:`STEP_TOPICS` (``/gu/line_angles``, ``/gu/drums``,
``/estimator/estimate``, ``/gu/steering_cmd``, ``/gu/main_drum_cmd``, ``/controller/state``,
``/reeling/state``); the first step (t = 0: the truth only, no samples to answer,
docs/interfaces.md) and the last :data:`IN_FLIGHT` steps (in flight when the nodes were
stopped) are not counted. A missing or duplicated stamp is a lost or repeated message.

Latched changes: the controller publishes ``/controller/reel_in_scale`` and
``/controller/reel_in_speed`` only when the value changes (:mod:`kite_gu.ros.latched`), and
both values are in every ``/controller/state``. The rule applied to the recorded states of
the counted steps gives the changes the controller published there; the recorded latched
messages must begin with exactly these, in order (up to :data:`IN_FLIGHT` changes of the last
steps may follow). A change lost from a depth-1 writer's history cannot be recovered by any
reader: this is the only way one run shows it. A controller restarted mid-run (the process
fault ``kill:controller_node@T``) publishes its current values again, which shows here as
unexpected (and its lost steps as missing).

    from kite_gu.analysis.completeness import check
    report = check("bags/run1/bag")  # report["complete"]
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from kite_gu.analysis import rawbag
from kite_gu.ros import interface as itf
from kite_gu.ros import latched
from kite_gu.ros.fastmsg import read_stamp

STEP_TOPICS = (
    itf.LINE_ANGLES,
    itf.DRUMS,
    itf.ESTIMATE,
    itf.STEERING_CMD,
    itf.MAIN_DRUM_CMD,
    itf.CONTROLLER_STATE,
    itf.REELING_STATE,
)
#: latched topic -> (its joint in /controller/state, the publishing rule)
LATCHED = {
    itf.REEL_IN_SCALE: ("reel_in_scale", latched.scale_changed),
    itf.REEL_IN_SPEED: ("reel_in_speed", latched.speed_changed),
}
IN_FLIGHT = 3  # steps at the end that may lack their answers when the nodes are stopped
_F64 = struct.Struct("<d")


def _float64(data: bytes) -> float:
    """``std_msgs/Float64.data`` of a CDR message."""
    if data[:2] == rawbag.CDR_LE and len(data) == 12:
        return _F64.unpack_from(data, 4)[0]
    return float(rawbag.decode("std_msgs/msg/Float64", data).data)


def _compare(want: list[float], got: list[float], rule) -> dict:
    """The recorded changes ``got`` against the published ``want``: how many of ``want`` are
    not in ``got`` (in order); how many of ``got`` are unexpected: before its last match, the
    ones that matched nothing; after it (the last steps' changes), more than
    :data:`IN_FLIGHT`, or a value that is no change by ``rule`` (a restarted controller saying
    its value again)."""
    i = lost = 0
    first_lost = None
    for k, v in enumerate(want):
        j = i
        while j < len(got) and not latched.same(got[j], v):
            j += 1
        if j == len(got):  # not recorded (the rest still matched from i)
            lost += 1
            first_lost = k if first_lost is None else first_lost
            continue
        i = j + 1
    unexpected = i - (len(want) - lost)
    tail = got[i:]
    unexpected += max(0, len(tail) - IN_FLIGHT)
    prev = got[i - 1] if i else float("nan")
    for v in tail[:IN_FLIGHT]:
        unexpected += not rule(prev, v)
        prev = v
    return {
        "published": len(want),
        "recorded": len(got),
        "lost": lost,
        "unexpected": unexpected,
        "first_lost": first_lost,
    }


def check(bag: str | Path) -> dict:
    """Every step's messages and every latched change in ``bag`` (a lockstep run's).

    Returns
    -------
    dict
        ``steps`` (counted), ``truncated`` (why, or ""), ``topics`` (per step topic:
        ``messages``, ``missing_steps``, ``repeated_steps``, ``first_missing_s``), ``latched``
        (per latched topic: ``published``, ``recorded``, ``lost``, ``unexpected``,
        ``first_lost`` (index of the first lost change)), ``complete`` (nothing lost, nothing
        repeated, nothing unexpected, not truncated)

    Raises
    ------
    kite_gu.bag.BagError
        not a bag, or unreadable
    """
    wanted = (itf.SIM_STATE, *STEP_TOPICS, *LATCHED)
    raw = rawbag.read_raw(bag, lambda have: [t for t in wanted if t in have], wanted)
    stamps = {}
    for topic in (itf.SIM_STATE, *STEP_TOPICS):
        msgs = raw.messages.get(topic, [])
        s = [read_stamp(d) for _, d in msgs]
        stamps[topic] = np.array([a * 1_000_000_000 + b for a, b in s if a is not None], np.int64)
    steps = np.unique(stamps[itf.SIM_STATE])[1:]
    end = steps[-IN_FLIGHT] if steps.size > IN_FLIGHT else np.int64(0)
    want = steps[steps < end]
    out: dict = {"steps": int(want.size), "truncated": raw.truncated or "", "topics": {}}
    for topic in STEP_TOPICS:
        got = stamps[topic]
        uniq, counts = np.unique(got[got < end], return_counts=True)
        missing = np.setdiff1d(want, uniq)
        out["topics"][topic] = {
            "messages": int(got.size),
            "missing_steps": int(missing.size),
            "repeated_steps": int(np.sum(counts > 1)),
            "first_missing_s": float(missing[0] * 1e-9) if missing.size else None,
        }
    states = raw.messages.get(itf.CONTROLLER_STATE, [])
    names = itf.CONTROLLER_NAMES
    state, lacking = rawbag.read_joints_by_name(states, names)  # an older bag's layout too
    _, first = np.unique(state.stamp_ns, return_index=True)  # stamp order, repeats once
    counted = first[state.stamp_ns[first] < end]
    out["latched"] = {}
    for topic, (joint, rule) in LATCHED.items():
        got = [_float64(d) for _, d in raw.messages.get(topic, [])]
        if not state.stamp_ns.size or joint in lacking:
            out["latched"][topic] = {"recorded": len(got), "unchecked": f"no {joint} in states"}
            continue
        values = state.position[counted, names.index(joint)].tolist()
        out["latched"][topic] = _compare(latched.published(values, rule), got, rule)
    out["complete"] = (
        not out["truncated"]
        and all(t["missing_steps"] + t["repeated_steps"] == 0 for t in out["topics"].values())
        and all(t.get("lost", 1) + t.get("unexpected", 1) == 0 for t in out["latched"].values())
    )
    return out


def summary(report: dict) -> str:
    """One line: what :func:`check` found."""
    lost = sum(t["missing_steps"] for t in report["topics"].values())
    repeated = sum(t["repeated_steps"] for t in report["topics"].values())
    checked = [t for t in report["latched"].values() if "unchecked" not in t]
    changes = sum(t["published"] for t in checked)
    lost_changes = sum(t["lost"] for t in checked)
    unexpected = sum(t["unexpected"] for t in checked)
    text = (
        f"bag: {report['steps']} steps x {len(report['topics'])} topics, {lost} lost, "
        f"{repeated} repeated; {changes} latched changes, {lost_changes} lost, "
        f"{unexpected} unexpected"
    )
    unchecked = [k for k, t in report["latched"].items() if "unchecked" in t]
    if unchecked:
        text += f"; not checked: {', '.join(unchecked)}"
    if report["truncated"]:
        text += "; truncated"
    return text + (" (complete)" if report["complete"] else " (NOT complete)")
