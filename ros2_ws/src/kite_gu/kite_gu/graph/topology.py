"""Which node publishes and subscribes which topic: the one definition the launcher waits on.

The graph is connected when, for every topic, each started node that subscribes it is seen as
a subscriber and each started node that publishes it is seen as a publisher (both sides of
discovery, counted from an observer's participant), and each of those publishers has matched
the subscriptions (:func:`matches`, as the nodes report it). ``tests/graph/test_graph_topology.py``
checks these tables against the endpoints the running nodes actually create.
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Iterable, Mapping

from kite_gu.ros import interface as itf

SIM_STREAMS = (
    itf.CLOCK,
    itf.LINE_ANGLES,
    itf.DRUMS,
    itf.WIND,
    itf.SIM_ODOM,
    itf.SIM_WIND,
    itf.SIM_STATE,
)
"""what sim_node publishes besides its diagnostics"""

PUBLISHES: dict[str, tuple[str, ...]] = {
    "sim_node": (*SIM_STREAMS, itf.DIAGNOSTICS),
    "estimator_node": (itf.ESTIMATE, itf.ESTIMATED_WIND, itf.DIAGNOSTICS),
    "controller_node": (
        itf.STEERING_CMD,
        itf.CONTROLLER_STATE,
        itf.PHASE,
        itf.REEL_IN_SCALE,
        itf.REEL_IN_SPEED,
        itf.DIAGNOSTICS,
    ),
    "reeling_node": (itf.MAIN_DRUM_CMD, itf.REELING_STATE, itf.DIAGNOSTICS),
    "recorder_node": (itf.DIAGNOSTICS,),
    "viz_node": (itf.VIZ_MARKERS, itf.DIAGNOSTICS),
    "foxglove_bridge": (itf.DIAGNOSTICS,),
}
"""node -> the topics it publishes"""

SUBSCRIBES: dict[str, tuple[str, ...]] = {
    "sim_node": (itf.STEERING_CMD, itf.MAIN_DRUM_CMD),
    "estimator_node": (itf.LINE_ANGLES, itf.DRUMS, itf.WIND, itf.PHASE, itf.CONTROLLER_STATE),
    "controller_node": (itf.ESTIMATE,),
    "reeling_node": (itf.DRUMS, itf.PHASE, itf.CONTROLLER_STATE),
    "viz_node": (itf.ESTIMATE, itf.CONTROLLER_STATE, itf.PHASE),
    "recorder_node": tuple(sorted({t for n, ts in PUBLISHES.items() for t in ts})),
}
SUBSCRIBES["foxglove_bridge"] = SUBSCRIBES["recorder_node"]  # it serves what it finds, too
"""node -> the topics it subscribes (the recorder and the Foxglove bridge: everything the
graph publishes)"""

CONTAINED = ("estimator_node", "controller_node", "reeling_node")
"""the nodes ``--compose`` runs in one container process"""

CLOCK_SUBSCRIBERS = ("controller_node", "recorder_node")
"""the started nodes that subscribe ``/clock`` (besides the launcher's monitor): the
controller, which reads the newest ``/clock`` when it answers a lost input
(:data:`LOCKSTEP_ARGS`, ``kite_gu.ros.polled``), and the recorder, whose log times are sim
time (it subscribes once ``/clock`` has a publisher, so only after sim_node is up). The same
with ``--compose``."""

CONTAINER_ARGS: tuple[str, ...] = ("-p", "lockstep:=true")
"""the arguments that run the control nodes in lockstep with sim_node, each in its own process
(:data:`LOCKSTEP_ARGS`) or all in the container (``--compose``, whose ``--ros-args`` apply to
each of its nodes): on the wall clock with ``lockstep:=true``, their outputs carry their
inputs' stamps (``/clock`` on sim time, 100 messages per sim second, would wake each of them
every step for their diagnostics' stamps). The controller's watchdog stamps its neutral
commands with the step the ground unit waits for: the newest ``/clock``, which it reads when it
needs it (``kite_gu.ros.polled``)."""

LOCKSTEP_ARGS: dict[str, tuple[str, ...]] = dict.fromkeys(CONTAINED, CONTAINER_ARGS)
"""node -> its lockstep arguments (:data:`CONTAINER_ARGS` for each control node)"""


BACKGROUND_PREFIX: tuple[str, ...] = ("nice", "-n", "10")
"""the command prefix of the nodes off the control path (recorder, viz_node, foxglove_bridge)
in real time: a lower CPU priority, so that on a machine of few cores the estimator, the
controller and the reeling answer the samples first (their DDS threads too: ``nice`` runs
the process at that niceness from its start; a steering p99 about 0.3 ms lower,
docs/benchmarks.md). Raising one's own niceness needs no privilege. In lockstep the recorder
keeps the default priority, as the sim's pace does not wait for it and its queue must not
grow."""


RT_PRIORITY_MAX = 98
"""the highest ``--rt-priority`` (the recorder of a lockstep run takes one more, and
SCHED_FIFO ends at 99)"""


def realtime_prefix(priority: int) -> tuple[str, ...]:
    """The command prefix that runs a process, every thread it starts included, under the
    real-time policy SCHED_FIFO at ``priority`` (util-linux ``chrt``): the control path
    (sim_node, the estimator, controller and reeling or their container) with
    ``--rt-priority N``, and a lockstep run's recorder at N + 1.

    A SCHED_FIFO thread runs as soon as it is ready and until it blocks, ahead of every
    normal process, so a wake-up along the control path no longer waits for a time slice of
    another process on a machine of few cores. In lockstep the recorder must sit above the
    control path, not below: below it, it was starved and lost 40 k of 210 k messages in a
    recorded cycle (docs/benchmarks.md). The kernel's real-time throttling
    (``/proc/sys/kernel/sched_rt_runtime_us``, by default 95 % of each second) leaves the
    rest of the machine its share. Needs CAP_SYS_NICE or an ``RLIMIT_RTPRIO`` (``ulimit -r``)
    of at least the priority: :func:`check_realtime`."""
    return ("chrt", "--fifo", str(priority))


def check_realtime(priority: int) -> str | None:
    """Why ``priority`` cannot be used here (a sentence), or ``None`` when it can: in range,
    ``chrt`` found, and a process allowed to take SCHED_FIFO at it (tried with ``true``)."""
    if not 1 <= priority <= RT_PRIORITY_MAX:
        return f"expected a SCHED_FIFO priority 1-{RT_PRIORITY_MAX}, got {priority}"
    if shutil.which("chrt") is None:
        return "chrt (util-linux) is not on PATH"
    tried = subprocess.run(
        [*realtime_prefix(priority + 1), "true"], capture_output=True, text=True, check=False
    )
    if tried.returncode != 0:
        why = tried.stderr.strip().splitlines()[-1] if tried.stderr.strip() else "refused"
        return (
            f"SCHED_FIFO at priority {priority + 1} is not allowed here ({why}); it needs "
            "CAP_SYS_NICE (e.g. root) or an RLIMIT_RTPRIO of at least that (ulimit -r, "
            "/etc/security/limits.conf rtprio)"
        )
    return None


LOCKSTEP_INPUTS: dict[str, tuple[str, ...]] = {
    "estimator_node": (itf.LINE_ANGLES, itf.DRUMS, itf.WIND),
    "controller_node": (itf.ESTIMATE,),
    "reeling_node": (itf.DRUMS,),
}
"""the subscriptions a control node in lockstep makes only once its output reaches the node
that answers it (``kite_gu.ros.connect.when_connected``): the controller's once sim_node takes
its commands, the estimator's once the controller takes its estimate, the reeling's once
sim_node takes its command. They cannot appear before sim_node is up, so :func:`wanted` leaves
them out when ``sim_node`` is not among the nodes (waiting for them then only ran into the
nodes' 10 s timeout)."""


def wanted(
    nodes: Iterable[str],
    topics: Iterable[str] | None = None,
    subscribes: Mapping[str, Iterable[str]] | None = None,
) -> dict[str, tuple[int, int]]:
    """``{topic: (publishers, subscribers)}`` the started ``nodes`` give each topic.

    Only topics some started node subscribes or publishes are listed; ``topics`` narrows the
    result further; ``subscribes`` replaces the table's entry of a node (a recorder told to
    record some topics only). Without ``sim_node`` among the nodes, the control nodes'
    :data:`LOCKSTEP_INPUTS` are left out. A node name not in the tables raises ``KeyError``.
    """
    nodes = list(nodes)
    subs = dict(SUBSCRIBES)
    if "sim_node" not in nodes:
        for n, late in LOCKSTEP_INPUTS.items():
            subs[n] = tuple(t for t in subs[n] if t not in late)
    subs.update(subscribes or {})
    out: dict[str, list[int]] = {}
    for n in nodes:
        for t in PUBLISHES[n]:
            out.setdefault(t, [0, 0])[0] += 1
        for t in subs[n]:
            out.setdefault(t, [0, 0])[1] += 1
    keep = None if topics is None else set(topics)
    return {t: (p, s) for t, (p, s) in sorted(out.items()) if keep is None or t in keep}


def clock_subscribers(nodes: Iterable[str]) -> int:
    """How many ``/clock`` subscriptions the started ``nodes`` make (:data:`CLOCK_SUBSCRIBERS`,
    the same with the control nodes in one container): what sim_node is told to wait for
    (``sim.startup_clock_subscribers``, with the monitor's one more), so that none of them
    misses the first steps."""
    return sum(1 for n in nodes if n in CLOCK_SUBSCRIBERS)


def sim_startup_args(started: Iterable[str], watchers: int) -> list[str]:
    """sim_node's start-up waits after the nodes ``started`` (and ``watchers`` more ``/clock``
    subscriptions of the launcher's own: its monitor, probes): with a recorder among them, 3
    subscribers of its streams (estimator, reeling, recorder) so nothing is lost at the start
    (without: nothing beyond its inputs' subscribers), and every ``/clock`` subscription
    (:func:`clock_subscribers` plus ``watchers``), so none of them misses the first steps."""
    started = list(started)
    want = 3 if "recorder_node" in started else 0
    clocks = watchers + clock_subscribers(started)
    return [
        "-p",
        f"sim.startup_subscribers:={want}",
        "-p",
        f"sim.startup_clock_subscribers:={clocks}",
    ]


def links(
    nodes: Iterable[str], subscribes: Mapping[str, Iterable[str]] | None = None
) -> dict[str, tuple[int, int]]:
    """The topics with both a publisher and a subscriber among ``nodes`` and their counts:
    what must be discovered on both sides before data may flow."""
    return {t: (p, s) for t, (p, s) in wanted(nodes, None, subscribes).items() if p and s}


def matches(
    nodes: Iterable[str],
    subscribes: Mapping[str, Iterable[str]] | None = None,
    extra: Mapping[str, int] | None = None,
) -> dict[str, dict[str, int]]:
    """``{node: {topic: subscriptions}}``: for each publisher among ``nodes`` of a topic of
    :func:`links`, how many subscriptions its writer must have matched, those of ``nodes``
    plus ``extra`` (``{topic: subscriptions}``, e.g. probes). Discovery on both sides
    (:func:`links`) is not yet a match: the writer sends to a subscription only once it has
    matched it, which its node reports (``kite_gu.ros.vocab.matched_key``)."""
    nodes = list(nodes)
    linked = links(nodes, subscribes)
    extra = dict(extra or {})
    out: dict[str, dict[str, int]] = {}
    for n in nodes:
        for t in PUBLISHES[n]:
            if t in linked or extra.get(t):
                out.setdefault(n, {})[t] = linked.get(t, (0, 0))[1] + extra.get(t, 0)
    return out
