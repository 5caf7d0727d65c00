"""The words every kite_gu node uses on the graph: diagnostic levels, flight phases, diagnostic
keys.

- Levels: the ``diagnostic_msgs/DiagnosticStatus`` constants themselves (bytes, what the
  message carries), never integer literals.
- Phases: :class:`Phase`, a ``str`` Enum whose values are the strings of
  :data:`kite_gu.core.control.PHASES`, in that order (the index is ``phase_code`` on
  ``/controller/state``); a member is the string itself on ``/controller/phase`` and in text.
- Diagnostic keys are snake_case: counters ``<what>`` or ``<what>_<input>``, per-topic values
  ``<what>_<topic>`` with the topic written by :func:`topic_key` (``/gu/drums`` ->
  ``gu_drums``).
"""

from __future__ import annotations

from enum import Enum

from diagnostic_msgs.msg import DiagnosticStatus

from kite_gu.core import control as ctl

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR
STALE = DiagnosticStatus.STALE
LEVELS = (OK, WARN, ERROR, STALE)


class Phase(str, Enum):
    """The supervisor's phases with the strings the core and ``/controller/phase`` use."""

    TRACTION = ctl.TRACTION
    TRANSITION = ctl.TRANSITION
    RETRACTION = ctl.RETRACTION
    SAFE = ctl.SAFE
    DONE = ctl.DONE

    # the value in text, as a plain str would print (Python 3.10 and 3.12 alike)
    __str__ = str.__str__
    __format__ = str.__format__

    @property
    def code(self) -> int:
        """Index in :data:`kite_gu.core.control.PHASES` (``phase_code`` of the state)."""
        return _CODES[self]

    @classmethod
    def parse(cls, text: str) -> Phase | None:
        """The phase named ``text`` exactly, else ``None``."""
        try:
            return cls(text)
        except ValueError:
            return None


_CODES = {p: i for i, p in enumerate(Phase)}
if tuple(p.value for p in Phase) != ctl.PHASES:  # pragma: no cover - a core change
    raise ImportError("kite_gu.ros.vocab.Phase is out of step with kite_gu.core.control.PHASES")


MATCHED = "matched_subscribers"
"""the diagnostic key prefix of the subscriptions a node's publisher of a topic has matched
(:func:`matched_key`)"""


def matched_key(topic: str) -> str:
    """The diagnostic key of how many subscriptions the node's publisher of the fully
    qualified ``topic`` has matched: the writer's own count, which the launcher waits on
    (``kite_gu.graph.observe``)."""
    return topic_key(MATCHED, topic)


def topic_key(prefix: str, topic: str) -> str:
    """A snake_case diagnostic key for a value about ``topic``: ``prefix_gu_drums``."""
    return f"{prefix}_{topic.strip('/').replace('/', '_')}"
