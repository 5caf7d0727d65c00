"""When the controller publishes its latched reel-in values (the one definition).

``controller_node`` publishes ``/controller/reel_in_scale`` and ``/controller/reel_in_speed``
(latched, the writer keeping its last 1000 changes: ``interface.CHANGES_QOS``) only when the
value changes, and puts both into every step's ``/controller/state`` too. The same rule applied
to the recorded states therefore gives every change the controller published, which is how a
bag is checked for a lost change (:mod:`kite_gu.analysis.completeness`): a change gone from
the writer's history cannot be recovered by any reader, so nothing else would show it.

Plain Python, no rclpy.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

#: [m/s] the smallest change of the scheduled reel-in speed that is published
SPEED_RESOLUTION = 1e-3


def same(a: float, b: float) -> bool:
    """``a == b``, NaN equal to NaN."""
    return a == b or (a != a and b != b)


def scale_changed(last: float, new: float) -> bool:
    """Whether a reel-in scale ``new`` is published after ``last`` (NaN: none yet): on any
    change, NaN equal to NaN."""
    return not same(last, new)


def speed_changed(last: float, new: float) -> bool:
    """Whether a scheduled reel-in speed ``new`` is published after ``last`` (NaN: none yet):
    never NaN (not scheduled), else the first one and every change of
    :data:`SPEED_RESOLUTION` or more."""
    if not new == new:
        return False
    return not (last == last and abs(new - last) < SPEED_RESOLUTION)


class Latch:
    """The last published value of one latched topic and its rule."""

    def __init__(self, changed: Callable[[float, float], bool]) -> None:
        self.changed = changed
        self.last = math.nan

    def offer(self, value: float) -> bool:
        """Whether ``value`` is to be published (then it is the new last value)."""
        if not self.changed(self.last, value):
            return False
        self.last = value
        return True


def published(values: Iterable[float], changed: Callable[[float, float], bool]) -> list[float]:
    """The values a :class:`Latch` with ``changed`` publishes when offered ``values`` in order."""
    latch = Latch(changed)
    return [v for v in values if latch.offer(v)]
