"""The grid of the envelope: its axes, the cells (:class:`Cell`, the chessboard veer sign),
what every cell shares (:class:`Setup`) and the parameters, time limit and cost of a cell."""

from __future__ import annotations

import itertools
import zlib
from collections.abc import Sequence
from dataclasses import dataclass

from kite_gu import scenario
from kite_gu.core.errors import ConfigError
from kite_gu.core.params import SystemParams

CONTROLLERS = ("elevation", "velocity_angle")
WIND_SPEEDS = (3.0, 3.5, 4.0, 4.6, 5.0, 6.0, 8.0, 10.0)
DIRECTIONS = (-0.5, 0.0, 0.5)
SIDES = ("left", "right")
TURBULENCES = (0.0, 0.1)
REEL_IN_SPEEDS = (1.5, 2.5, 3.5)
SHEAR = 0.14  # 1/7 power law, open land
DIRECTION_ERROR = 0.3  # [rad] anemometer vs the wind at VEER_HEIGHT
VEER_HEIGHT = 110.0  # [m] typical height of the retraction
CYCLES = 2

#: the ``--quick`` cells (``W0``, ``phi_W``, side, turbulence, reel-in, veer sign), each flown
#: with both controllers
QUICK = (
    (3.0, 0.5, "left", 0.0, 2.5, 1),
    (5.0, -0.5, "right", 0.1, 2.5, -1),
    (8.0, 0.0, "left", 0.0, 3.5, -1),
)


AXES = ("controller", "wind_speed", "wind_direction", "side", "turbulence", "reel_in_speed")


@dataclass(frozen=True)
class Cell:
    """One point of the grid (SI units, radians); ``veer_sign`` is ``+1`` or ``-1``."""

    controller: str
    wind_speed: float
    wind_direction: float
    side: str
    turbulence: float
    reel_in_speed: float
    veer_sign: int

    @property
    def seed(self) -> int:
        """Deterministic seed of the cell, the same for both controllers."""
        key = (
            f"{self.wind_speed:g}|{self.wind_direction:g}|{self.side}|{self.turbulence:g}|"
            f"{self.reel_in_speed:g}|{self.veer_sign:+d}"
        )
        return zlib.crc32(key.encode()) % 2**31

    def label(self) -> str:
        return (
            f"{self.controller} W0={self.wind_speed:g} phi_W={self.wind_direction:+g} "
            f"{self.side} I={self.turbulence:g} v_in={self.reel_in_speed:g} "
            f"veer{'+' if self.veer_sign > 0 else '-'}"
        )


@dataclass(frozen=True)
class Setup:
    """What every cell shares: the shear, the direction error, the cycles, the base."""

    shear: float = SHEAR
    direction_error: float = DIRECTION_ERROR
    veer_height: float = VEER_HEIGHT
    cycles: int = CYCLES
    params: str | None = None
    sets: tuple[str, ...] = ()
    duration: float | None = None


def make_cells(
    controllers: Sequence[str] = CONTROLLERS,
    wind_speeds: Sequence[float] = WIND_SPEEDS,
    directions: Sequence[float] = DIRECTIONS,
    sides: Sequence[str] = SIDES,
    turbulences: Sequence[float] = TURBULENCES,
    reel_in_speeds: Sequence[float] = REEL_IN_SPEEDS,
) -> list[Cell]:
    """Every cell of the grid, with the chessboard veer sign (module docstring)."""
    cells = []
    for c in controllers:
        for (iw, w), (id_, d), (is_, s), (it, ti), (ir, v) in itertools.product(
            enumerate(wind_speeds),
            enumerate(directions),
            enumerate(sides),
            enumerate(turbulences),
            enumerate(reel_in_speeds),
        ):
            sign = 1 if (iw + id_ + is_ + it + ir) % 2 == 0 else -1
            cells.append(Cell(c, float(w), float(d), s, float(ti), float(v), sign))
    return cells


def quick_cells(controllers: Sequence[str] = CONTROLLERS) -> list[Cell]:
    """The ``--quick`` subset: :data:`QUICK` with each controller."""
    return [Cell(c, *q) for c in controllers for q in QUICK]


def veer(cell: Cell, setup: Setup, reference_height: float) -> float:
    """``wind.veer`` [rad/m] of ``cell``: ``direction_error`` off at ``veer_height``."""
    span = setup.veer_height - reference_height
    if not span > 0.0:
        raise ConfigError(
            f"--veer-height {setup.veer_height:g} m must be above wind.reference_height "
            f"{reference_height:g} m (where W0 and phi_W are given)"
        )
    return cell.veer_sign * setup.direction_error / span


def cell_scenario(cell: Cell, setup: Setup) -> scenario.Scenario:
    """The validated parameters of ``cell`` (:func:`kite_gu.scenario.build`)."""
    # the reference height of W0 and phi_W, where the veer starts (a --set may move it)
    base = scenario.build(setup.params, sets=setup.sets)
    return scenario.build(
        setup.params,
        sets=setup.sets,
        retraction=cell.controller,
        cycles=setup.cycles,
        wind_speed=cell.wind_speed,
        wind_direction=cell.wind_direction,
        reel_in_speed=cell.reel_in_speed,
        turbulence=cell.turbulence,
        seed=cell.seed,
        side=cell.side,
        shear=setup.shear,
        veer=veer(cell, setup, base.params.wind.reference_height),
    )


def cell_duration(params: SystemParams) -> float:
    """Time limit [s] of a cell: generous for its cycles even at the slowest reel-in."""
    c = params.control
    slowest = min(-c.reeling.retraction_speed, max(c.reeling.min_reel_in_speed, 0.25))
    span = c.supervisor.max_length - c.supervisor.min_length
    return 300.0 + max(c.supervisor.cycles, 1) * (250.0 + span / slowest)


def cell_cost(cell: Cell, setup: Setup) -> float:
    """Expected sim time [s] of a cell, for the estimate of the time left only."""
    return setup.cycles * (150.0 + 100.0 / cell.reel_in_speed)
