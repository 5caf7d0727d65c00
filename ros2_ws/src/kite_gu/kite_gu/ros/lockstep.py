"""The ground unit's command handling and stepping, without ROS: what sim_node decides.

sim_node (kite_gu.nodes.sim_node) wires these classes to the graph: it decodes the command
bytes (kite_gu.ros.codecs), hands each well-formed command to :meth:`Lockstep.command`, steps
the simulator when told to and publishes. Nothing here imports rclpy or reads a clock: every
wall time is an argument (``now``, seconds of a monotonic clock), so the protocol can be
tested with hand-made sequences (tests/test_lockstep.py).

Command acceptance (:class:`CommandGate`, one per command topic)
    One source per topic: the first ``header.frame_id`` heard is followed; another source
    takes over only after the followed one was silent for ``source_timeout`` (a restarted
    node); commands from any other source are ignored (``ignored_commands``,
    ``ignored_<topic>``). A command is applied only if its stamp is newer than the last applied
    one of its topic (else ``stale_commands``, ``stale_<topic>``) and not after the last
    published step (else ``future_commands``); an applied command becomes the topic's last
    command, and its latency is measured (kite_gu.ros.latency).

Lockstep (:class:`Lockstep`, ``mode == "lockstep"``)
    ``waiting`` -> ``running`` -> ``ended``. After step ``k`` is published the commands stamped
    ``t_k`` are waited for, one per topic; the second one completes the step. A step without a
    drums sample does not wait for the drum command, one without drums and line angles waits
    for neither (nothing to answer). At the wall deadline the step goes on with the last
    command of each topic that did not answer (``missed_deadlines``, ``missed_<topic>``). A
    fresh command with another stamp does not count for the handshake (``late_commands``) but
    is the topic's last command. In ``realtime`` mode nothing is waited for: each step takes the
    last commands.

Counters go to the ``count`` callable given (sim_node's diagnostics counters), in the order
they happen.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from .latency import LatencyTracker

STEERING = "steering_cmd"
MAIN_DRUM = "main_drum_cmd"
TOPICS = (STEERING, MAIN_DRUM)

WAITING, RUNNING, ENDED = "waiting", "running", "ended"
LOCKSTEP, REALTIME = "lockstep", "realtime"

Count = Callable[[str], None]


@dataclass(frozen=True, slots=True)
class Verdict:
    """What became of one well-formed command.

    accepted
        it is its topic's last command now (fresh, from the followed source)
    kind
        ``fresh``, ``ignored`` (another source), ``stale`` (not newer than the last applied),
        ``future`` (after the last published step)
    message
        the diagnostic text of a refusal (empty when accepted)
    log, log_throttled
        a warning to log (a second source, throttled; the followed source changed, once)
    step_complete
        with it both commands of the pending lockstep step are in: step now
    """

    accepted: bool
    kind: str
    message: str = ""
    log: str = ""
    log_throttled: bool = False
    step_complete: bool = False


class CommandGate:
    """Acceptance of one command topic: the source followed, the last applied stamp and
    value, the control latency.

    ``owners`` is shared by the gates of one ground unit (topic -> the source followed, in
    the order the topics first had one), ``initial`` the value until the first command.
    """

    def __init__(
        self,
        topic: str,
        initial: float,
        dt_ns: int,
        source_timeout: float,
        owners: dict[str, str | None],
        count: Count,
    ) -> None:
        self.topic = topic
        self.value = float(initial)  # the last valid command
        self.last_ns = -1  # stamp of the last applied command
        self.source_timeout = source_timeout
        self.owners = owners
        self.owner_seen = -math.inf  # wall time of the followed source's last command
        self.latency = LatencyTracker(dt_ns)
        self._count = count

    def _source(self, source: str | None, now: float) -> Verdict | None:
        """``None`` when ``source`` is followed (maybe from now on), else the refusal."""
        topic = self.topic
        owner = self.owners.get(topic)
        if source == owner:
            self.owner_seen = now
            return None
        silent = now - self.owner_seen
        if owner is None or silent > self.source_timeout:
            self.owners[topic] = source
            self.owner_seen = now
            if owner is None:
                return None
            self._count("source_changes")
            return Verdict(
                True,
                "fresh",
                log=f"{topic}: command source {owner!r} silent for {silent:.2f} s; following "
                f"{source!r}",
            )
        self._count("ignored_commands")
        self._count(f"ignored_{topic}")
        return Verdict(
            False,
            "ignored",
            message=f"ignored {topic} from {source!r} (following {owner!r})",
            log=f"ignored {topic} from a second source {source!r}; following {owner!r}",
            log_throttled=True,
        )

    def accept(
        self, ns: int, value: float, source: str | None, now: float, last_step_ns: int
    ) -> Verdict:
        """Offer a well-formed command stamped ``ns`` [ns]; ``last_step_ns`` is the stamp of
        the last published step."""
        changed = self._source(source, now)
        if changed is not None and not changed.accepted:
            return changed
        log = changed.log if changed is not None else ""
        topic = self.topic
        if ns <= self.last_ns:
            self._count("stale_commands")
            self._count(f"stale_{topic}")
            text = f"dropped {topic} stamped {ns * 1e-9:.3f} s: not newer"
            return Verdict(False, "stale", message=text, log=log)
        if ns > last_step_ns:
            self._count("future_commands")
            text = f"dropped {topic} stamped {ns * 1e-9:.3f} s: after the last step"
            return Verdict(False, "future", message=text, log=log)
        self.last_ns = ns
        self.value = value
        self.latency.arrived(ns, now)
        return Verdict(True, "fresh", log=log)


class Lockstep:
    """The ground unit's stepping protocol (module docstring); time is always an argument.

    Parameters
    ----------
    mode : str
        ``lockstep`` or ``realtime``
    dt_ns : int
        step period [ns]; step ``k`` is stamped ``k * dt_ns``
    delta0, torque0 : float
        the commands until the first ones arrive (the first period is integrated with them)
    source_timeout : float
        wall time [s] a followed command source may be silent before another takes over
    count : callable
        ``count(key)`` for each counted event
    """

    def __init__(
        self,
        mode: str,
        dt_ns: int,
        delta0: float,
        torque0: float,
        source_timeout: float,
        count: Count,
    ) -> None:
        if mode not in (LOCKSTEP, REALTIME):
            raise ValueError(f"mode must be {LOCKSTEP} or {REALTIME}, got {mode!r}")
        if dt_ns <= 0:
            raise ValueError(f"dt_ns must be > 0, got {dt_ns}")
        self.mode = mode
        self.dt_ns = dt_ns
        self._count = count
        self.owners: dict[str, str | None] = {}
        self.gates = {
            STEERING: CommandGate(STEERING, delta0, dt_ns, source_timeout, self.owners, count),
            MAIN_DRUM: CommandGate(MAIN_DRUM, torque0, dt_ns, source_timeout, self.owners, count),
        }
        self.pending: dict[str, float | None] = {STEERING: None, MAIN_DRUM: None}
        self.state = WAITING
        self.k = 0  # index of the last published step
        self.t_k_ns = 0
        self.deadline = math.inf  # wall time the pending step goes on without its answers
        self.ended = ""
        self.crashed = False
        self.t_run = math.nan  # wall time stepping began
        self.t_end = math.nan

    # ------------------------------------------------------------------------ commands
    def command(self, topic: str, ns: int, value: float, source: str | None, now: float):
        """A well-formed command of ``topic`` (:data:`STEERING` or :data:`MAIN_DRUM`) at wall
        time ``now``: the :class:`Verdict`; ``step_complete`` says to step now."""
        v = self.gates[topic].accept(ns, value, source, now, self.t_k_ns)
        if not v.accepted:
            return v
        if self.state == RUNNING and self.mode == LOCKSTEP and self.pending[topic] is None:
            if ns == self.t_k_ns:
                self.pending[topic] = value
                if not self.waiting():
                    return Verdict(True, v.kind, log=v.log, step_complete=True)
                return v
            self._count("late_commands")
        return v

    def last(self) -> tuple[float, float]:
        """The last valid steering and drum commands."""
        return self.gates[STEERING].value, self.gates[MAIN_DRUM].value

    def waiting(self) -> bool:
        """Whether a command of the pending step is still to come."""
        return self.pending[STEERING] is None or self.pending[MAIN_DRUM] is None

    # ------------------------------------------------------------------------- stepping
    def start(self, now: float) -> None:
        """Stepping begins (the node publishes ``t = 0``, then steps)."""
        self.state = RUNNING
        self.t_run = now

    def take(self) -> tuple[float, float]:
        """The commands of the step about to be integrated: each topic's answer to the
        pending step, else its last command. The pending step is cleared."""
        d, tq = self.pending[STEERING], self.pending[MAIN_DRUM]
        delta, torque = self.last()
        self.pending[STEERING] = self.pending[MAIN_DRUM] = None
        return (delta if d is None else d), (torque if tq is None else tq)

    def stepped(self, line_angles: bool, drums: bool) -> int:
        """Step ``k + 1`` was integrated; ``line_angles`` and ``drums`` say which of those
        samples it publishes (in lockstep what has no sample is not waited for). Returns its
        stamp [ns]."""
        self.k += 1
        self.t_k_ns = self.k * self.dt_ns
        if self.mode == LOCKSTEP and not drums:
            # without drums (a dropout, a slower sensor) the reeling has nothing to answer,
            # without drums and line angles the estimator neither: those commands stay
            self.pending[MAIN_DRUM] = self.gates[MAIN_DRUM].value
            if not line_angles:
                self.pending[STEERING] = self.gates[STEERING].value
        return self.t_k_ns

    def samples_sent(self, now: float) -> None:
        """The samples of step ``k`` went out at wall time ``now`` (for the latency)."""
        for gate in self.gates.values():
            gate.latency.sent(self.t_k_ns, now)

    def duration_reached(self, duration: float) -> bool:
        """Whether step ``k`` is the last one of a run of ``duration`` [s] (0: no end)."""
        return duration > 0.0 and self.t_k_ns >= int(round(duration * 1e9)) - self.dt_ns // 2

    def advance(
        self, step: Callable[[float, float], bool], clock: Callable[[], float], deadline: float
    ) -> None:
        """Lockstep: integrate with :meth:`take`'s commands through ``step(delta, torque)``
        (which publishes the next step and says whether to go on), arm the wall deadline
        ``clock() + deadline``, and go on at once while nothing is to be waited for."""
        while True:
            if not step(*self.take()):
                return
            self.deadline = clock() + deadline
            if self.waiting():
                return

    def deadline_passed(self, now: float) -> bool:
        """At the wall time ``now``: whether the pending lockstep step goes on without its
        missing answers (counted)."""
        if not (self.state == RUNNING and self.mode == LOCKSTEP and now >= self.deadline):
            return False
        self._count("missed_deadlines")
        for topic in TOPICS:
            if self.pending[topic] is None:
                self._count(f"missed_{topic}")
        return True

    def realtime_commands(self) -> tuple[float, float] | None:
        """Real time: the commands of the next step (the last ones), ``None`` unless
        running."""
        return self.last() if self.state == RUNNING else None

    def end(self, reason: str, crashed: bool, now: float) -> None:
        """No more steps: ``duration`` reached, or the simulation ended (``crashed``)."""
        self.state = ENDED
        self.ended = reason
        self.crashed = crashed
        self.deadline = math.inf
        self.t_end = now

    # --------------------------------------------------------------------------- report
    def real_time_factor(self, now: float) -> float:
        """Sim seconds per wall second since stepping began (NaN before)."""
        if math.isnan(self.t_run):
            return math.nan
        end = self.t_end if self.state == ENDED else now
        wall = end - self.t_run
        return self.t_k_ns * 1e-9 / wall if wall > 0.0 else math.nan

    def command_sources(self) -> str:
        """``topic=source`` of each followed source, ``none`` before the first."""
        return ", ".join(f"{k}={v}" for k, v in self.owners.items()) or "none"
