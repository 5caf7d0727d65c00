"""The plant's records: wing, tether, environment, steering actuator, main and steering drums,
and the initial state of a run (the point-mass model of ``docs/model.md``).
"""

from __future__ import annotations

import math

from ..errors import ConfigError
from .schema import cross_rule, param, record
from .sources import PAPER_CTRL, PAPER_SYS

# Aerodynamic table of a 9 m^2 surf kite (public simulator data of the reference group; C_L
# there is already scaled by 0.8), see ../shared/notes/physics-and-control.md.
_AERO_ALPHA_DEG = (-8.5, 0.0, 6.0, 10.0, 14.0, 16.0, 18.0, 20.0)
_AERO_CL = (-0.118, 0.266, 0.522, 0.670, 0.792, 0.842, 0.867, 0.826)
_AERO_CD = (0.010, 0.013, 0.048, 0.083, 0.128, 0.154, 0.181, 0.218)
_AERO_SRC = "9 m^2 surf kite, public simulator data of the reference group (C_L scaled by 0.8)"


@record
class WingParams:
    area: float = param(9.0, "m^2", "effective wing area A", 0.0, lo_open=True, source=PAPER_SYS)
    span: float = param(2.7, "m", "wing span d_s", 0.0, lo_open=True, source=PAPER_SYS)
    mass: float = param(2.45, "kg", "wing mass m", 0.0, lo_open=True, source=PAPER_SYS)
    base_pitch: float = param(
        math.radians(-0.5),
        "rad",
        "base pitch alpha_0: angle of attack = alpha_0 + Delta_alpha (-0.5 deg); the paper's "
        "second experiment flew with it 'slightly increased' (+1.0 deg: E_eq fitted 3.2)",
        math.radians(-10.0),
        math.radians(20.0),
        source="calibrated: the paper's fit of eqn:CWTFmodel on this wing's traction data gives "
        "C_L 0.81 and E_eq 3.67 (the first experiment's 0.8 and 3.7; docs/model.md)",
    )
    parasitic_drag: float = param(
        0.04,
        "-",
        "drag coefficient added to the table's C_D (bridle, tubes, surface)",
        0.0,
        1.0,
        source="calibrated with base_pitch (docs/model.md): the table's C_D alone (0.013 at "
        "0 deg) is a sailplane's, not a surf kite's",
    )
    aero_alpha: tuple[float, ...] = param(
        tuple(math.radians(a) for a in _AERO_ALPHA_DEG),
        "rad",
        "angle-of-attack breakpoints of the aerodynamic table (strictly increasing)",
        source=_AERO_SRC,
    )
    aero_cl: tuple[float, ...] = param(
        _AERO_CL, "-", "lift coefficient C_L at aero_alpha", source=_AERO_SRC
    )
    aero_cd: tuple[float, ...] = param(
        _AERO_CD, "-", "wing drag coefficient C_D at aero_alpha", 0.0, source=_AERO_SRC
    )


@cross_rule(WingParams)
def _wing_rules(w: WingParams, path: str) -> None:
    n = len(w.aero_alpha)
    if len(w.aero_cl) != n or len(w.aero_cd) != n or n < 2:
        raise ConfigError(
            f"{path}aero_alpha/aero_cl/aero_cd: need equal lengths >= 2, got "
            f"{n}, {len(w.aero_cl)}, {len(w.aero_cd)}"
        )
    if any(b <= a for a, b in zip(w.aero_alpha, w.aero_alpha[1:], strict=False)):
        raise ConfigError(f"{path}aero_alpha: must be strictly increasing, got {w.aero_alpha}")


@record
class TetherParams:
    n_lines: int = param(
        3,
        "-",
        "number of lines (main + two steering lines)",
        1,
        3,
        source="paper, sec:SystemDescription",
    )
    diameter: float = param(0.003, "m", "line diameter d_t", 0.0, lo_open=True, source=PAPER_SYS)
    density: float = param(970.0, "kg/m^3", "line material density rho_t", 0.0, source=PAPER_SYS)
    drag_coefficient: float = param(
        1.2,
        "-",
        "line drag coefficient C_D,l (lumped into C_D,eq)",
        0.0,
        3.0,
        source="chosen in the usual 1.0-1.2 range of the reference group's models",
    )
    inertia_mass_fraction: float = param(
        1.0 / 3.0,
        "-",
        "share of the line mass added to the inertia of the point mass",
        0.0,
        1.0,
        source="straight rigid line rotating about the GU: kinetic energy m_t v^2/6",
    )
    gravity_mass_fraction: float = param(
        0.5,
        "-",
        "share of the line mass added to the gravity force on the point mass",
        0.0,
        1.0,
        source="uniform straight line: its weight acts at half the line length",
    )


@record
class EnvironmentParams:
    air_density: float = param(
        1.2, "kg/m^3", "air density rho", 0.0, lo_open=True, source=PAPER_SYS
    )
    gravity: float = param(
        9.81, "m/s^2", "gravitational acceleration g", 0.0, 20.0, source="standard"
    )


@record
class ActuatorParams:
    omega_cl: float = param(
        78.0,
        "rad/s",
        "actuation loop natural frequency omega_cl",
        0.0,
        lo_open=True,
        source=PAPER_CTRL,
    )
    zeta_cl: float = param(
        0.7, "-", "actuation loop damping zeta_cl", 0.0, lo_open=True, source=PAPER_CTRL
    )
    k_delta: float = param(
        1.0,
        "-",
        "mechanical actuation ratio K_delta (delta = K_delta delta_m)",
        0.0,
        lo_open=True,
        source=PAPER_CTRL,
    )
    delta_max: float = param(
        1.0,
        "m",
        "steering position limit |delta_m|",
        0.0,
        lo_open=True,
        source="chosen: the public simulator saturates the line "
        "difference at 1 m; must stay below the span",
    )
    delta_rate_max: float = param(
        3.0,
        "m/s",
        "steering rate limit |d delta_m / dt|",
        0.0,
        lo_open=True,
        source="chosen (not given by the paper)",
    )


@record
class MainDrumParams:
    radius: float = param(
        0.16,
        "m",
        "main drum radius r_d",
        0.0,
        lo_open=True,
        source="20 kW ground station of another group (notes)",
    )
    inertia: float = param(
        0.2,
        "kg m^2",
        "inertia J of drum, gear and generator at the drum",
        0.0,
        lo_open=True,
        source="20 kW ground station of another group",
    )
    torque_max: float = param(
        480.0,
        "N m",
        "motor torque limit |T_m| (3 kN of line force)",
        0.0,
        lo_open=True,
        source="chosen for the 10 kW generator",
    )
    power_max: float = param(
        10_000.0,
        "W",
        "motor power limit |T_m omega|",
        0.0,
        lo_open=True,
        source="paper, sec:SystemDescription (10 kW)",
    )
    friction: float = param(
        0.0, "N m s/rad", "viscous friction of the drum axis", 0.0, source="neglected by default"
    )


@record
class SteeringDrumParams:
    radius: float = param(0.1, "m", "steering drum radius", 0.0, lo_open=True, source="chosen")
    power_max: float = param(
        5_000.0,
        "W",
        "power limit |torque omega| of each steering motor",
        0.0,
        lo_open=True,
        source="paper, sec:SystemDescription (5 kW)",
    )
    torque_max: float = param(
        100.0,
        "N m",
        "torque limit of each steering motor (1 kN of line tension at the default radius)",
        0.0,
        lo_open=True,
        source="chosen: 5 kW at a rated speed of 50 rad/s (5 m/s of line at 0.1 m, above the "
        "paper's 2.5 m/s reel-in plus half the 3 m/s steering rate) (docs/model.md)",
    )
    tension_fraction: float = param(
        0.0,
        "-",
        "share of the line force carried by each steering line (loads the steering motors; "
        "the main drum still takes the whole force)",
        0.0,
        0.3,
        hi_open=True,
        source="the point-mass model puts the whole force on the main line",
    )


@record
class InitialState:
    theta: float = param(0.5, "rad", "elevation", 0.0, math.pi / 2, lo_open=True, hi_open=True)
    phi: float = param(0.0, "rad", "azimuth", -math.pi, math.pi)
    r: float = param(50.0, "m", "tether length (line released)", 1.0, 1000.0)
    theta_dot: float = param(0.0, "rad/s", "elevation rate", -10.0, 10.0)
    phi_dot: float = param(0.0, "rad/s", "azimuth rate", -10.0, 10.0)
    r_dot: float = param(0.0, "m/s", "reel-out speed", -20.0, 20.0)
    delta: float = param(0.0, "m", "initial steering position delta_m", -5.0, 5.0)
