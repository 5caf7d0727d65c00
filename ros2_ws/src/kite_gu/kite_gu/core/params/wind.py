"""The simulated wind (``kite_gu.core.wind``): mean speed and direction, shear, veer,
turbulence and the wind events.
"""

from __future__ import annotations

import math

from .faults import DirectionChange, Gust
from .schema import param, record, seq


@record
class WindParams:
    speed: float = param(
        5.0,
        "m/s",
        "mean wind speed W0 at the reference height",
        0.0,
        40.0,
        source="paper, sec:results (W0 = 5 m/s)",
    )
    direction: float = param(
        0.0,
        "rad",
        "wind direction phi_W at the reference height (the "
        "direction the wind blows towards, from e_x)",
        -math.pi,
        math.pi,
        source="paper convention, eqn:L_W",
    )
    reference_height: float = param(
        5.0,
        "m",
        "height at which speed and direction are given",
        0.1,
        1000.0,
        source="anemometer height of the prototype",
    )
    shear_exponent: float = param(
        0.0,
        "-",
        "power-law shear W(z) = W0 (z/z_ref)^a (0: the paper's uniform wind)",
        0.0,
        1.0,
        source="paper, eqn:L_W",
    )
    min_height: float = param(
        0.5, "m", "heights below this use the wind at this height", 0.01, 100.0
    )
    veer: float = param(
        0.0, "rad/m", "direction change with height above the reference", -0.05, 0.05
    )
    turbulence_intensity: float = param(
        0.0, "-", "std of each relative turbulence component", 0.0, 1.0
    )
    turbulence_time_constant: float = param(
        4.0, "s", "correlation time of the turbulence (first-order Gauss-Markov)", 0.0, lo_open=True
    )
    vertical_turbulence_ratio: float = param(
        0.5, "-", "vertical/longitudinal turbulence std", 0.0, 2.0
    )
    gusts: tuple[Gust, ...] = seq(Gust, "gust events")
    direction_changes: tuple[DirectionChange, ...] = seq(DirectionChange, "direction changes")
