"""What the simulated ground unit is told (:class:`Commands`) and what it truly does
(:class:`Truth`): the records of :mod:`kite_gu.core.simulator`'s interface, apart from the
plant so that a module that only reads or writes them (the message codecs of every node) does
not load the compiled model. :mod:`kite_gu.core.simulator` exports both."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Commands:
    """What the ground unit is told to do.

    delta_ref : float
        steering reference ``delta_ref`` [m]; ``> 0`` shortens the left line and turns the wing
        counter-clockwise as seen from the GU.
    motor_torque : float
        main motor torque reference ``T_m`` [N m]; ``> 0`` pulls the line in (brakes reel-out).
    """

    delta_ref: float = 0.0
    motor_torque: float = 0.0


@dataclass(frozen=True, slots=True)
class Truth:
    """True state and internals of the simulated system at time ``t`` (SI units, radians).

    ``steering_tension`` is the tension of each steering line [N]. ``steering_torques`` are the
    torques of the (left, right) steering motors [N m], ``> 0`` pulling the line in as
    ``motor_torque``, after their torque and power limits; ``steering_powers`` [W] are each
    torque times its drum's speed in the pull-in direction, i.e. the power the motor delivers
    to its line (``> 0`` reeling in against the tension, ``< 0`` braking a line that pays
    out).
    """

    t: float
    theta: float
    phi: float
    r: float
    theta_dot: float
    phi_dot: float
    r_dot: float
    line_released: float
    reel_speed: float
    delta: float
    delta_dot: float
    line_force: float
    motor_torque: float
    taut: bool
    position: tuple[float, float, float]
    velocity: tuple[float, float, float]
    wind_at_kite: tuple[float, float, float]
    wind_at_anemometer: tuple[float, float, float]
    alpha: float
    c_l: float
    c_d_eq: float
    apparent_wind: float
    psi: float
    steering_lengths: tuple[float, float]
    steering_tension: float
    steering_torques: tuple[float, float]
    steering_powers: tuple[float, float]
