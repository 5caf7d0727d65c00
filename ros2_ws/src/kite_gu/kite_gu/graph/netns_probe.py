"""Observer and report for :mod:`kite_gu.graph.netns_split` (scripts/netns_split.sh: the
graph split over two network namespaces, the link cut for a while).

    python -m kite_gu.graph.netns_probe probe --name NAME --out EVENTS.jsonl [--status FILE]
        [--watch TOPIC ...] [--expect-node NODE ...] [--gap S]
    python -m kite_gu.graph.netns_probe report --gu EVENTS --ctl EVENTS --cut-down T
        --cut-up T [--metrics metrics.json] [--started FILE] [--out report.json]

(``scripts/netns_probe.py`` runs the same.)

``probe`` is a ROS node that only listens (it publishes nothing of the graph's topics). It
writes one JSON object per line, each with ``wall`` (system time, ``time.time()``: the same
clock on both namespaces of one machine, and the clock the launcher reads for the cut):

* ``created``: the node exists (before any discovery);
* ``node_seen``: a node of ``--expect-node`` first appears in the graph (discovery time);
* ``first``: the first message on a watched topic;
* ``gap``: a watched topic had no message for more than ``--gap`` wall seconds (``from``,
  ``to``, ``len``; the stamps before and after), written when the next message arrives;
* ``phase``: each ``/controller/phase`` message;
* ``diag``: each ``/diagnostics`` status of the kite_gu nodes (level, message, values);
* ``end``: message counts per watched topic, the last gap still open (``open_gap``).

``--status FILE`` is rewritten about ten times per wall second with the latest ``/clock``
value [s] (the launcher polls it to cut the link at a given sim time).

``report`` joins both event files with the wall times of the cut and prints (and writes)
the figures: discovery times, the sim_node's missed deadlines and late commands before,
during and after the cut, the controller's phases and diagnostics around it, and the time
until commands and samples flowed again after the link came back.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import time
from collections.abc import Iterable
from pathlib import Path

from kite_gu.ros import interface as itf

COMMANDS = ("/gu/steering_cmd", "/gu/main_drum_cmd")
NODES = ("sim_node", "estimator_node", "controller_node", "reeling_node", "recorder_node")


def subscriptions(watch: Iterable[str]) -> tuple[str, ...]:
    """The topics a probe watching ``watch`` subscribes (the launcher waits for them)."""
    watch = tuple(watch)
    clock = () if itf.CLOCK in watch else (itf.CLOCK,)
    return (*watch, *clock, itf.PHASE, itf.DIAGNOSTICS)


# ----------------------------------------------------------------------------------- probe
def probe(args: argparse.Namespace) -> int:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Vector3Stamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    types = {
        itf.CLOCK: (Clock, itf.CLOCK_QOS),
        itf.LINE_ANGLES: (JointState, itf.STREAM_QOS),
        itf.DRUMS: (JointState, itf.STREAM_QOS),
        itf.WIND: (Vector3Stamped, itf.STREAM_QOS),
        itf.STEERING_CMD: (JointState, itf.STREAM_QOS),
        itf.MAIN_DRUM_CMD: (JointState, itf.STREAM_QOS),
        itf.ESTIMATE: (JointState, itf.STREAM_QOS),
        itf.CONTROLLER_STATE: (JointState, itf.STREAM_QOS),
        itf.REELING_STATE: (JointState, itf.STREAM_QOS),
    }
    for t in args.watch:
        if t not in types:
            print(f"netns_probe: error: cannot watch {t} (known: {sorted(types)})", file=sys.stderr)
            return 2

    out = open(args.out, "a", buffering=1)  # noqa: SIM115 - open for the node's lifetime

    def emit(ev: str, **kw) -> None:
        out.write(json.dumps({"wall": time.time(), "ev": ev, **kw}) + "\n")

    rclpy.init()
    node = Node(args.name, start_parameter_services=False)
    emit("created", name=args.name, pid=os.getpid())
    state = {"sim": math.nan}
    last: dict[str, list] = {}  # topic -> [wall of last message, stamp, count]

    def stamp_of(topic: str, data: bytes) -> float:
        msg = deserialize_message(data, types[topic][0])
        if topic == itf.CLOCK:
            return itf.from_time(msg.clock)
        return itf.from_time(msg.header.stamp)

    def on_msg(topic: str):
        def cb(data: bytes) -> None:
            now = time.time()
            st = stamp_of(topic, data)
            rec = last.get(topic)
            if rec is None:
                last[topic] = [now, st, 1]
                emit("first", topic=topic, stamp=st)
            else:
                if now - rec[0] > args.gap:
                    emit(
                        "gap",
                        topic=topic,
                        **{"from": rec[0], "to": now},
                        len=now - rec[0],
                        stamp_before=rec[1],
                        stamp_after=st,
                    )
                rec[0], rec[1] = now, st
                rec[2] += 1
            if topic == itf.CLOCK:
                state["sim"] = st

        return cb

    for t in args.watch:
        node.create_subscription(types[t][0], t, on_msg(t), types[t][1], raw=True)
    if itf.CLOCK not in args.watch:
        node.create_subscription(
            Clock, itf.CLOCK, lambda m: state.update(sim=itf.from_time(m.clock)), itf.CLOCK_QOS
        )

    def on_phase(msg: String) -> None:
        emit("phase", phase=msg.data, sim=state["sim"])

    def on_diag(msg: DiagnosticArray) -> None:
        for s in msg.status:
            name = s.name.removeprefix("kite_gu/")
            if name in NODES:
                values = {kv.key: kv.value for kv in s.values}
                emit(
                    "diag",
                    node=name,
                    level=int.from_bytes(s.level, "little")
                    if isinstance(s.level, bytes)
                    else int(s.level),
                    message=s.message,
                    values=values,
                    sim=state["sim"],
                )

    node.create_subscription(String, itf.PHASE, on_phase, itf.LATCHED_QOS)
    node.create_subscription(DiagnosticArray, itf.DIAGNOSTICS, on_diag, 100)

    stop = {"now": False}

    def on_signal(*_):
        stop["now"] = True

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    unseen = set(args.expect_node)
    next_status = 0.0
    # One executor for the node's lifetime: rclpy.spin_once(node) adds and removes the node on
    # every call, which rebuilds the wait set for each message; on a loaded machine the probe
    # then fell more than a second behind a graph flying at 2-2.5x real time, and the wall
    # times it logs (the gaps over the cut) were those of its backlog.
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok() and not stop["now"]:
            executor.spin_once(timeout_sec=0.01)
            now = time.time()
            if unseen:
                for n in set(node.get_node_names()) & unseen:
                    emit("node_seen", node=n)
                    unseen.discard(n)
            if args.status and now >= next_status:
                next_status = now + 0.1
                tmp = args.status + ".tmp"
                with open(tmp, "w") as f:
                    f.write(f"{state['sim']}\n")
                os.replace(tmp, args.status)
    finally:
        now = time.time()
        counts = {t: rec[2] for t, rec in last.items()}
        open_gap = {t: now - rec[0] for t, rec in last.items() if now - rec[0] > args.gap}
        emit("end", counts=counts, open_gap=open_gap, sim=state["sim"])
        out.close()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


# ---------------------------------------------------------------------------------- report
def _read(path: str) -> list[dict]:
    events = []
    for line in Path(path).read_text().splitlines():
        if line.strip():
            try:
                events.append(json.loads(line))
            except json.JSONDecodeError:
                pass  # a line cut by a kill
    return events


def _int(v, default=0) -> int:
    try:
        return int(float(v))
    except (TypeError, ValueError):
        return default


def _discovery(events: list[dict]) -> dict:
    """Times from the start of a probe to each remote node and its first messages."""
    created = next((e["wall"] for e in events if e["ev"] == "created"), math.nan)
    seen = {e["node"]: round(e["wall"] - created, 3) for e in events if e["ev"] == "node_seen"}
    first = {e["topic"]: round(e["wall"] - created, 3) for e in events if e["ev"] == "first"}
    return {"created": created, "node_seen_after_s": seen, "first_message_after_s": first}


def _gaps_over(events: list[dict], down: float, up: float) -> dict:
    """Per topic, the gap that spans the cut: its length and how long after the link came
    back the first message arrived (``resumed_after_up``)."""
    res = {}
    for e in events:
        if e["ev"] == "gap" and e["from"] <= up and e["to"] >= down:
            cur = res.get(e["topic"])
            if cur is None or e["len"] > cur["len"]:
                res[e["topic"]] = {
                    "len": round(e["len"], 3),
                    "last_before": round(e["from"] - down, 3),
                    "resumed_after_up": round(e["to"] - up, 3),
                    "stamp_before": e["stamp_before"],
                    "stamp_after": e["stamp_after"],
                }
    end = next((e for e in events if e["ev"] == "end"), None)
    if end:
        for topic, age in end["open_gap"].items():
            if topic not in res:
                res[topic] = {"len": round(age, 3), "resumed_after_up": None, "open": True}
    return res


def _diag_series(events: list[dict], node: str) -> list[dict]:
    return [e for e in events if e["ev"] == "diag" and e["node"] == node]


def report(args: argparse.Namespace) -> int:
    gu, ctl = _read(args.gu), _read(args.ctl)
    down, up = args.cut_down, args.cut_up
    rep: dict = {"cut": {"down": down, "up": up, "duration": round(up - down, 3)}}

    rep["discovery"] = {"gu_probe": _discovery(gu), "ctl_probe": _discovery(ctl)}
    if args.started:
        started = json.loads(Path(args.started).read_text())
        seen = {e["node"]: e["wall"] for e in gu + ctl if e["ev"] == "node_seen"}
        rep["discovery"]["node_seen_after_process_start_s"] = {
            n: round(seen[n] - started[n], 3) for n in started if n in seen
        }

    # sim_node: missed deadlines and late commands, last report before the cut and the last
    sim = _diag_series(gu, "sim_node")
    before = [e for e in sim if e["wall"] <= down]

    def val(e: dict | None, key: str) -> int:
        return _int(e["values"].get(key, 0)) if e else 0

    b, a = (before[-1] if before else None), (sim[-1] if sim else None)
    # the first report after the link is back that shows the count the run ends with: when
    # the missed deadlines stopped growing
    keys = ("missed_deadlines", "missed_steering_cmd", "missed_main_drum_cmd", "late_commands")
    rep["sim_node"] = {
        "before_cut": {k: val(b, k) for k in keys},
        "at_end": {k: val(a, k) for k in keys},
        "sim_time_at_cut": args.cut_sim,
        "sim_time_last_report_before_cut": float(b["values"].get("sim_time", "nan"))
        if b
        else math.nan,
        "sim_time_at_end": float(a["values"].get("sim_time", "nan")) if a else math.nan,
        "steps_at_end": val(a, "steps"),
        "levels": sorted({e["level"] for e in sim if down <= e["wall"] <= up + 5.0}),
        "messages_around_cut": sorted({e["message"] for e in sim if down <= e["wall"] <= up + 5.0}),
    }
    rep["sim_node"]["missed_since_cut"] = (
        rep["sim_node"]["at_end"]["missed_deadlines"]
        - rep["sim_node"]["before_cut"]["missed_deadlines"]
    )
    # the last growth of missed_deadlines, relative to the link coming back
    grow = [
        e["wall"]
        for p, e in zip(sim, sim[1:], strict=False)
        if val(e, "missed_deadlines") > val(p, "missed_deadlines")
    ]
    rep["sim_node"]["last_missed_report_after_up"] = round(grow[-1] - up, 3) if grow else None
    # controller: phase changes seen in its own namespace, and its diagnostics
    phases = [e for e in ctl if e["ev"] == "phase"]
    rep["controller"] = {
        "phases": [
            {"phase": e["phase"], "after_down": round(e["wall"] - down, 3), "sim": e["sim"]}
            for e in phases
        ],
        "diagnostics_in_cut": [
            {
                "after_down": round(e["wall"] - down, 3),
                "level": e["level"],
                "message": e["message"],
            }
            for e in _diag_series(ctl, "controller_node")
            if down <= e["wall"] <= up + 2.0
        ],
    }
    safe = [e for e in phases if e["phase"] == "safe" and down <= e["wall"] <= up + 1.0]
    rep["controller"]["safe_after_down"] = round(safe[0]["wall"] - down, 3) if safe else None
    resumed = [e for e in phases if safe and e["wall"] > safe[0]["wall"] and e["phase"] != "safe"]
    rep["controller"]["resumed_phase"] = resumed[0]["phase"] if resumed else None
    rep["controller"]["resumed_after_up"] = round(resumed[0]["wall"] - up, 3) if resumed else None
    last_ctl = _diag_series(ctl, "controller_node")
    if last_ctl:
        v = last_ctl[-1]["values"]
        rep["controller"]["counters_at_end"] = {
            k: v[k] for k in v if k.startswith(("input_lost", "input_back", "commands"))
        }
    est = _diag_series(ctl, "estimator_node")
    rep["estimator"] = {
        "messages_around_cut": sorted({e["message"] for e in est if down <= e["wall"] <= up + 2.0}),
    }

    rep["flow"] = {"gu_side": _gaps_over(gu, down, up), "ctl_side": _gaps_over(ctl, down, up)}
    # recovered: both commands reach the simulator again; deadlines missed from 2 s after that
    # (a report then may still count a step that was waiting when they came back)
    back = [rep["flow"]["gu_side"].get(t, {}).get("resumed_after_up") for t in COMMANDS]
    if all(b is not None for b in back):
        rec = up + max(back)
        rep["sim_node"]["commands_back_after_up"] = round(max(back), 3)
        later = [e for e in sim if e["wall"] >= rec + 2.0]
        rep["sim_node"]["missed_after_recovery"] = (
            val(a, "missed_deadlines") - val(later[0], "missed_deadlines") if later else None
        )
    else:
        rep["sim_node"]["commands_back_after_up"] = None
        rep["sim_node"]["missed_after_recovery"] = None

    if args.metrics and Path(args.metrics).exists():
        m = json.loads(Path(args.metrics).read_text())
        rep["metrics"] = {
            k: m.get(k)
            for k in (
                "complete_cycles",
                "within_safety_bounds",
                "missed_deadlines",
                "real_time_factor",
                "wall_time",
            )
        }

    text = json.dumps(rep, indent=2, default=str)
    if args.out:
        Path(args.out).write_text(text + "\n")
    _print_summary(rep)
    return 0


def _print_summary(rep: dict) -> None:
    p = lambda *a: print("[netns]", *a, file=sys.stderr)  # noqa: E731
    d = rep["discovery"]
    p(f"discovery across the link: ctl probe saw {d['ctl_probe']['node_seen_after_s']},")
    p(f"  gu probe saw {d['gu_probe']['node_seen_after_s']} (s after each probe was created)")
    if "node_seen_after_process_start_s" in d:
        p(f"  nodes seen after their process started [s]: {d['node_seen_after_process_start_s']}")
    s = rep["sim_node"]
    p(
        f"cut {rep['cut']['duration']:.2f} s at sim t = {s['sim_time_at_cut']:.2f} s: sim_node "
        f"missed deadlines {s['before_cut']['missed_deadlines']} -> "
        f"{s['at_end']['missed_deadlines']} ({s['missed_since_cut']} since the cut), late commands "
        f"{s['before_cut']['late_commands']} -> {s['at_end']['late_commands']}"
    )
    c = rep["controller"]
    if c["safe_after_down"] is not None:
        p(
            f"controller: phase safe {c['safe_after_down']:.2f} s after the cut, back to "
            f"{c['resumed_phase']} {c['resumed_after_up']} s after the link came back"
        )
    else:
        p(f"controller: no safe phase during the cut (phases: {c['phases']})")
    for side, gaps in rep["flow"].items():
        for topic, g in gaps.items():
            p(
                f"{side}: {topic} stopped {g.get('len')} s, first message "
                f"{g.get('resumed_after_up')} s after the link came back"
            )
    if "metrics" in rep:
        p(f"bag metrics: {rep['metrics']}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="netns_probe", description=__doc__.split("\n\n")[0].replace("\n", " ")
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("probe")
    a.add_argument("--name", required=True)
    a.add_argument("--out", required=True)
    a.add_argument("--status", default="")
    a.add_argument("--watch", action="append", default=[])
    a.add_argument("--expect-node", action="append", default=[])
    a.add_argument("--gap", type=float, default=0.3)
    r = sub.add_parser("report")
    r.add_argument("--gu", required=True)
    r.add_argument("--ctl", required=True)
    r.add_argument("--cut-down", type=float, required=True)
    r.add_argument("--cut-up", type=float, required=True)
    r.add_argument("--cut-sim", type=float, default=math.nan)
    r.add_argument("--metrics", default="")
    r.add_argument("--started", default="")
    r.add_argument("--out", default="")
    args = ap.parse_args(argv)
    return probe(args) if args.cmd == "probe" else report(args)


if __name__ == "__main__":
    sys.exit(main())
