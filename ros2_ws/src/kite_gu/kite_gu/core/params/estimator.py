"""The estimator's settings (``kite_gu.core.estimator``): filters, input health, wind and the
traction force model.
"""

from __future__ import annotations

from .. import laws
from .schema import choice, param, record
from .sources import PAPER_SYS

# Estimator settings (used by core/estimator/).
DIRECTION_SOURCES = ("auto", "anemometer", "traction")

_FILTER_SRC = "chosen: rate error about 0.01-0.02 rad/s in simulated figure-eights (tests)"


@record
class EstimatorParams:
    """Settings of :class:`Estimator` (SI units, radians)."""

    # --- angle filters (phi, theta) ---------------------------------------------------------
    angle_jerk_psd: float = param(
        2.0,
        "rad^2/s^5",
        "spectral density of the white jerk driving the phi and theta filters",
        0.0,
        lo_open=True,
        source=_FILTER_SRC,
    )
    angle_noise_std: float = param(
        0.0035,
        "rad",
        "line angle sensor noise std (measurement noise of the angle filters)",
        0.0,
        lo_open=True,
        source="line angle sensor (sensors.LineAngleSensorParams, 0.2 deg)",
    )
    angle_rate_init_std: float = param(
        1.0, "rad/s", "initial std of an angle rate (filter start)", 0.0, lo_open=True
    )
    angle_accel_init_std: float = param(
        1.0, "rad/s^2", "initial std of an angular acceleration", 0.0, lo_open=True
    )
    # --- line length filter -----------------------------------------------------------------
    length_jerk_psd: float = param(
        5.0,
        "m^2/s^5",
        "spectral density of the white jerk driving the line length filter",
        0.0,
        lo_open=True,
        source="chosen: reel accelerations of a few m/s^2 at phase switches",
    )
    length_noise_std: float = param(
        0.002,
        "m",
        "main drum encoder length noise std",
        0.0,
        lo_open=True,
        source="drum encoders (sensors.EncoderParams)",
    )
    speed_noise_std: float = param(
        0.02,
        "m/s",
        "main drum encoder speed noise std",
        0.0,
        lo_open=True,
        source="drum encoders (sensors.EncoderParams)",
    )
    length_rate_init_std: float = param(
        2.0, "m/s", "initial std of the reel-out speed", 0.0, lo_open=True
    )
    length_accel_init_std: float = param(
        2.0, "m/s^2", "initial std of the reel acceleration", 0.0, lo_open=True
    )
    # --- gamma_r ----------------------------------------------------------------------------
    c_fixed: float = param(
        0.0,
        "1/s",
        "regularization constant c of eqn:Gamma_reg; 0 means automatic: c = W_est / r_est",
        0.0,
        10.0,
        source="paper, ssec:Velocity_Angle_Based_Retraction (c about W0 / r)",
    )
    c_scale: float = param(
        1.0,
        "-",
        "factor on the automatic c = W_est / r (the paper: the behaviour is not sensitive to c; "
        "the reproduction sweeps this 0.5-2)",
        0.0,
        10.0,
        lo_open=True,
        source="paper, ssec:Velocity_Angle_Based_Retraction",
    )
    c_fallback: float = param(
        0.05,
        "1/s",
        "c used in automatic mode while no wind speed estimate is valid",
        0.0,
        10.0,
        lo_open=True,
        source="5 m/s over 100 m of line (paper, sec:results)",
    )
    # --- input health -----------------------------------------------------------------------
    line_angle_timeout: float = param(
        0.1, "s", "line angles are stale after this long without a good sample", 0.0, lo_open=True
    )
    drum_timeout: float = param(
        0.1, "s", "drum encoders are stale after this long", 0.0, lo_open=True
    )
    load_cell_timeout: float = param(
        0.1, "s", "load cell is stale after this long", 0.0, lo_open=True
    )
    anemometer_timeout: float = param(
        1.0, "s", "anemometer is stale after this long (it samples at 10 Hz)", 0.0, lo_open=True
    )
    wind_hold: float = param(
        60.0,
        "s",
        "a stale anemometer's last (low-passed) wind is used this long before the estimate "
        "becomes invalid (direction_source anemometer)",
        0.0,
        source="chosen: the wind direction changes over minutes; a dropout of the anemometer "
        "must not stop the crosswind flight (docs/faults.md)",
    )
    sync_timeout_wall: float = param(
        0.5,
        "s",
        "estimator_node: wall time a stamp waits for its line angles and drums before it is "
        "estimated with what arrived; that stream then counts as dropped out and later stamps "
        "do not wait for it until it is back",
        0.0,
        lo_open=True,
        source="chosen: far above the usual gap between the two topics of one step (tens of "
        "microseconds) and the scheduling stalls of a loaded machine, so a late sample is not "
        "taken for a dropout; paid once per dropout",
    )
    controller_wait_wall: float = param(
        0.5,
        "s",
        "estimator_node in lockstep: wall time a stamp waits for the controller's state of the "
        "step before (its phase decides the traction fit) before it goes by the newest one "
        "received; waited once when the controller stops answering (kite_gu.ros.previous_step)",
        0.0,
        source="chosen: as sync_timeout_wall, above the scheduling stalls of a loaded machine, "
        "so lockstep runs are the same run twice",
    )
    input_timeout_wall: float = param(
        1.0,
        "s",
        "estimator_node: wall time without line angles or drums after which it reports the "
        "input lost on /diagnostics (sim time may stand still meanwhile)",
        0.05,
        source="chosen: as control.supervisor.input_timeout_wall",
    )
    # --- wind -------------------------------------------------------------------------------
    direction_source: str = choice(
        "auto",
        DIRECTION_SOURCES,
        "wind direction used for gamma_r and by the supervisor, reported as phi_w: auto = the "
        "traction fit while it is valid (the direction where the wing flies, from the "
        "figure-eights' line force), else the anemometer; anemometer or traction alone",
        source="paper, ssec:Velocity_Angle_Based_Retraction: the direction at the wing from "
        "ground sensors or from the traction phase's line force (ZFM_TCST14); the ground "
        "anemometer can be 0.3 rad off the wing's wind (docs/control.md)",
    )
    wind_speed_source: str = choice(
        "auto",
        ("auto", "anemometer", "traction"),
        "wind speed at the wing reported as wind_speed and used for c (eqn:Gamma_reg) and the "
        "reel-in speed limit: auto = the traction fit while it is valid (it measures the wind "
        "where the wing flies), else the anemometer extrapolated with shear_exponent",
        source="chosen: the ground anemometer under-reads a sheared wind (paper, sec:results)",
    )
    force_time_constant: float = param(
        0.5,
        "s",
        "time constant of the load-cell low-pass reported as line_force (the elevation "
        "controller's feed-forward and gain schedule)",
        0.0,
        lo_open=True,
        source="chosen: averages the 5 N noise and gusts, follows the retraction's slow changes",
    )
    anemometer_time_constant: float = param(
        10.0,
        "s",
        "time constant of the anemometer low-pass (wind vector and speed)",
        0.0,
        lo_open=True,
        source="chosen: averages out gusts, follows slow direction changes",
    )
    anemometer_height: float = param(
        5.0, "m", "anemometer height z_a", 0.1, 100.0, source="paper, fig:GS1_front (about 5 m)"
    )
    shear_exponent: float = param(
        0.0,
        "-",
        "power-law shear W(z) = W_a (z / z_a)^a for the wing wind (about 0.14 over open land)",
        0.0,
        1.0,
        source="paper, eqn:L_W (uniform wind) and the simulator's default",
    )
    min_height: float = param(
        0.5, "m", "heights below this use the wind at this height", 0.01, 100.0
    )
    # --- traction force model (eqn:CWTFmodel) -----------------------------------------------
    air_density: float = param(
        1.2, "kg/m^3", "air density rho", 0.0, lo_open=True, source=PAPER_SYS
    )
    wing_area: float = param(9.0, "m^2", "wing area A", 0.0, lo_open=True, source=PAPER_SYS)
    lift_coefficient: float = param(
        0.8,
        "-",
        "C_L in traction",
        0.0,
        lo_open=True,
        source="paper, sec:results: C_L = 0.8 fitted to flight data",
    )
    efficiency: float = param(
        3.5,
        "-",
        "equivalent efficiency E_eq in traction",
        0.0,
        lo_open=True,
        source="paper, sec:results: E_eq = 3.2-3.7 fitted to flight data",
    )
    gravity_mass: float = param(
        3.5,
        "kg",
        "mass whose weight the line carries besides the traction force (wing + half the lines)",
        0.0,
        source="wing 2.45 kg (tab:system_params) + half of three 100 m lines",
    )
    traction_window: float = param(
        20.0,
        "s",
        "length of the sliding window of the traction fit (a few figure-eights)",
        0.0,
        lo_open=True,
        source="chosen: 3-4 figure-eights of about 6 s",
    )
    traction_min_samples: int = param(
        300, "-", "minimum samples in the window for a traction estimate", 3
    )
    traction_min_phi_spread: float = param(
        0.1,
        "rad",
        "minimum circular std of phi in the window (the fit needs crosswind motion)",
        0.0,
        lo_open=True,
        source="chosen: figure-eights of +-0.3 rad have about 0.2 rad",
    )
    traction_hold: float = param(
        120.0,
        "s",
        "a traction estimate stays valid this long after its last traction data (retraction)",
        0.0,
    )

    def traction_coefficient(self) -> float:
        """``Ccal`` of ``eqn:CWTFmodel`` from ``rho, A, C_L, E_eq`` [kg/m]."""
        return laws.traction_coefficient(
            self.air_density, self.wing_area, self.lift_coefficient, self.efficiency
        )
