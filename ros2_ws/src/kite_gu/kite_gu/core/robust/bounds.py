"""Uncertainty bounds of the retraction loops: the operating ranges
(:class:`RetractionUncertainty`) and the intervals derived from them (package docstring,
"Default bounds"), and the intervals of the scheduled elevation loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .. import laws
from ..params import PAPER_CTRL, PAPER_SYS, EnvironmentParams, WingParams, param, record


@record
class RetractionUncertainty:
    """Operating ranges of the retraction phase from which the vertex bounds are derived."""

    r_min: float = param(50.0, "m", "shortest line length", 0.0, lo_open=True, source=PAPER_SYS)
    r_max: float = param(150.0, "m", "longest line length", 0.0, lo_open=True, source=PAPER_SYS)
    reel_in_speed_min: float = param(
        0.5,
        "m/s",
        "slowest reel-in speed |r_dot| (r_dot = -speed)",
        0.0,
        source="chosen: a slow reel-in, below the paper's sweep (fig:TrackErr_PwrCycles_Rdot)",
    )
    reel_in_speed_max: float = param(
        4.0,
        "m/s",
        "fastest reel-in speed |r_dot|",
        0.0,
        source="chosen: upper end of the paper's reel-in speeds (2.5 m/s nominal)",
    )
    wind_speed_min: float = param(
        4.5,
        "m/s",
        "lowest wind speed W0",
        0.0,
        lo_open=True,
        source="chosen: paper's experiments 4.6-5 m/s; below about 4.2 m/s the table's elevation "
        "gains are not quadratically stable over r = 50-150 m (module docstring)",
    )
    wind_speed_max: float = param(
        8.0, "m/s", "highest wind speed W0", 0.0, lo_open=True, source="chosen (paper: 3-6 m/s)"
    )
    lift_coefficient_min: float = param(
        0.6,
        "-",
        "lowest lift coefficient C_L in retraction",
        0.0,
        lo_open=True,
        source="chosen around the paper's fit C_L = 0.8 and the aero table near 10-14 deg",
    )
    lift_coefficient_max: float = param(
        0.85, "-", "highest lift coefficient C_L", 0.0, lo_open=True, source="chosen"
    )
    efficiency_min: float = param(
        3.0,
        "-",
        "lowest equivalent efficiency E_eq",
        0.0,
        lo_open=True,
        source="chosen around the paper's fits E_eq = 3.2-3.7",
    )
    efficiency_max: float = param(
        5.0, "-", "highest equivalent efficiency E_eq", 0.0, lo_open=True, source="chosen"
    )
    phi_offset_max: float = param(
        0.3,
        "rad",
        "largest |phi - phi_W - pi/2| of the wing around the border of the wind window",
        0.0,
        math.pi / 2,
        hi_open=True,
        source="chosen: the wing passes the GU slightly upwind while reeling in (sec:results)",
    )
    theta_ref: float = param(
        1.0,
        "rad",
        "elevation reference",
        0.0,
        math.pi / 2,
        lo_open=True,
        hi_open=True,
        source=PAPER_CTRL,
    )


def _check_interval(name: str, lo: float, hi: float) -> None:
    if not lo <= hi:
        raise ValueError(f"{name}: lower bound {lo} is above the upper bound {hi}")


@dataclass(frozen=True)
class UncertaintyBounds:
    """Intervals ``(lo, hi)`` of the uncertain quantities (SI units)."""

    r: tuple[float, float]
    r_dot: tuple[float, float]  # negative when reeling in
    apparent_wind: tuple[float, float]  # |W_a|
    tangent_wind: tuple[float, float]  # |W_a^p|
    steering_gain: tuple[float, float]  # K of eqn:GammaDotLawCoeffs1 [1/(m s)]
    c_r: tuple[float, float]  # C r of eqn:C_gain [m/s^2 per m of delta]
    theta_ref: float = 1.0
    g: float = 9.81

    @property
    def c_theta(self) -> tuple[float, float]:
        """Interval of ``C`` over all line lengths (``c_r / r``), used by ``coords="box"``."""
        return (self.c_r[0] / self.r[1], self.c_r[1] / self.r[0])

    @property
    def tangent_wind_over_r(self) -> tuple[float, float]:
        """Interval of ``|W_a^p| / r``."""
        return (self.tangent_wind[0] / self.r[1], self.tangent_wind[1] / self.r[0])


def bounds_from_ranges(
    ranges: RetractionUncertainty | None = None,
    wing: WingParams | None = None,
    env: EnvironmentParams | None = None,
) -> UncertaintyBounds:
    """Bounds of ``K``, ``C r``, ``|W_a|``, ``|W_a^p|`` from the operating ranges (defaults:
    :class:`RetractionUncertainty`, the table's wing ``A = 9, d_s = 2.7, m = 2.45`` and
    ``rho = 1.2``). All gains are monotone in each range, so the extreme corners bound them."""
    u = RetractionUncertainty() if ranges is None else ranges
    wing = WingParams() if wing is None else wing
    env = EnvironmentParams() if env is None else env
    _check_interval("r", u.r_min, u.r_max)
    _check_interval("reel_in_speed", u.reel_in_speed_min, u.reel_in_speed_max)
    _check_interval("wind_speed", u.wind_speed_min, u.wind_speed_max)
    _check_interval("lift_coefficient", u.lift_coefficient_min, u.lift_coefficient_max)
    _check_interval("efficiency", u.efficiency_min, u.efficiency_max)
    sin_lo = math.cos(u.phi_offset_max)
    wa = (
        math.hypot(u.wind_speed_min, u.reel_in_speed_min),
        math.hypot(u.wind_speed_max, u.reel_in_speed_max),
    )
    wp = (u.wind_speed_min * sin_lo, u.wind_speed_max)

    def k_of(c_l: float, w_a: float, e_eq: float) -> float:
        rho, area, mass, span = env.air_density, wing.area, wing.mass, wing.span
        return laws.steering_gain(rho, c_l, area, w_a, mass, span, e_eq)

    def cr_of(c_l: float, e_eq: float, w0: float, s: float, w_a: float) -> float:
        # r = 1 m: C r of eqn:C_gain; phi_rel with sin(phi_rel) = s
        return laws.elevation_gain(
            env.air_density, wing.area, c_l, 1.0, wing.mass, wing.span, e_eq, w0, math.asin(s), w_a
        )

    return UncertaintyBounds(
        r=(u.r_min, u.r_max),
        r_dot=(-u.reel_in_speed_max, -u.reel_in_speed_min),
        apparent_wind=wa,
        tangent_wind=wp,
        steering_gain=(
            k_of(u.lift_coefficient_min, wa[0], u.efficiency_max),
            k_of(u.lift_coefficient_max, wa[1], u.efficiency_min),
        ),
        c_r=(
            cr_of(u.lift_coefficient_min, u.efficiency_max, u.wind_speed_min, sin_lo, wa[0]),
            cr_of(u.lift_coefficient_max, u.efficiency_min, u.wind_speed_max, 1.0, wa[1]),
        ),
        theta_ref=u.theta_ref,
        g=env.gravity,
    )


@dataclass(frozen=True)
class ScheduledBounds:
    """Intervals ``(lo, hi)`` of the scheduled loop's uncertain quantities (SI units)."""

    r: tuple[float, float]  # line length [m]
    r_dot: tuple[float, float]  # reel speed [m/s], negative when reeling in
    rho: tuple[float, float]  # C / C_hat [-]
    theta_ref: float = 1.0
    g: float = 9.81
