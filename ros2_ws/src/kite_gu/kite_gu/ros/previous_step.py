"""Which controller step a node's step goes by, chosen by stamp (no rclpy: unit-tested
alone).

The reeling answers the drums of step ``k`` with the torque for the controller's phase,
reel-in scale and reel-in speed, and the estimator fits the traction wind only while the
controller flies traction. Both take these from the controller's output of the step before,
``k - 1``: the controller's answer to step ``k`` is not there yet. Taken from whatever message
arrived last (the latched ``/controller/phase``, ``/controller/reel_in_scale``), the value a
step gets depends on which of two publishers' messages the node happened to receive first, and
two lockstep runs of the same scenario part (they did, at the first transition, where the scale
changes every step). :class:`PreviousStep` picks instead, from the stamped
``/controller/state`` messages received, the newest one stamped before the node's step and at
or after the node's previous step, and says *wait* while it has not arrived: in lockstep the
ground unit waits for every answer, so it does arrive, and a run is the same run twice.

Waiting is bounded (``wait_wall`` wall seconds, from when the node's step was ready): a
controller that stopped answering (killed, stopped, its estimate input lost) costs one wait,
after which the steps go on with the newest state received and the latched phase if it came
later (the controller's watchdog publishes ``safe`` there), without waiting again until a state
arrives. With ``wait_wall = 0`` (real-time mode, where the ground unit does not wait) the
newest state before the step is taken at once.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, replace

from kite_gu.ros.vocab import Phase


@dataclass(frozen=True)
class ControlStep:
    """What a node takes from one controller step."""

    ns: int
    """stamp of the controller step [ns] (-1: no step, the defaults)"""
    phase: Phase
    reel_in_scale: float = 1.0
    """0-1 (``ControlOutput.reel_in_scale``)"""
    reel_in_speed: float = math.nan
    """[m/s] > 0, NaN: not scheduled (``ControlOutput.reel_in_speed``)"""
    reel_out_factor: float = math.nan
    """> 0, NaN: no settings schedule (``ControlOutput.reel_out_factor``)"""


NO_STEP = ControlStep(-1, Phase.TRACTION)
"""before the controller said anything: traction, full scale, the requested reel-in speed"""


class PreviousStep:
    """The controller steps received, and the choice for a node's step (module docstring).

    Parameters
    ----------
    wait_wall : float
        how long a ready step waits for the controller's step before it [s] (wall); 0: never
    keep : int
        controller steps kept (the newest)
    """

    def __init__(self, wait_wall: float, keep: int = 16):
        if not (wait_wall >= 0.0):
            raise ValueError(f"wait_wall must be >= 0, got {wait_wall!r}")
        self.wait_wall = float(wait_wall)
        self.keep = int(keep)
        self._ns: list[int] = []  # stamps, ascending
        self._steps: list[ControlStep] = []
        self._latched: Phase | None = None  # a /controller/phase newer than the last state
        self._following = True  # the controller has been answering: worth waiting for
        self.timeouts = 0
        """waits that ran out (each a step that went by the newest state, not its own)"""

    def add(self, step: ControlStep) -> None:
        """A ``/controller/state`` arrived."""
        i = bisect.bisect_left(self._ns, step.ns)
        if i < len(self._ns) and self._ns[i] == step.ns:
            self._steps[i] = step  # the same stamp again: the later message wins
        else:
            self._ns.insert(i, step.ns)
            self._steps.insert(i, step)
            if len(self._ns) > self.keep:
                del self._ns[0], self._steps[0]
        self._latched = None
        self._following = True

    def latched(self, phase: Phase) -> None:
        """A ``/controller/phase`` arrived (used only when no state answers a step)."""
        self._latched = phase

    def choose(
        self, ns: int, prev_ns: int, ready_wall: float, now_wall: float, force: bool = False
    ) -> ControlStep | None:
        """The controller step for the node's step stamped ``ns`` [ns], whose previous step
        was ``prev_ns`` (-1: none), ready since ``ready_wall``; ``None``: wait and ask again
        (when a state arrives, or later). ``force``: never wait."""
        i = bisect.bisect_left(self._ns, ns)  # the states stamped before ns: [0, i)
        best = self._steps[i - 1] if i else None
        if best is not None and best.ns >= prev_ns:
            return best  # the controller's step since the node's previous one
        if prev_ns < 0:
            return self._fallback(best)  # the first step: there is no step before it
        if self._following and not force:
            if now_wall - ready_wall < self.wait_wall:
                return None
            self.timeouts += 1
        self._following = False
        return self._fallback(best)

    def _fallback(self, best: ControlStep | None) -> ControlStep:
        step = best if best is not None else NO_STEP
        if self._latched is not None and self._latched != step.phase:
            step = replace(step, phase=self._latched)
        return step
