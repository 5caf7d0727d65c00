"""The simulated three-drum ground unit and kite: ``reset()``, then ``step(commands, dt)``.

A step holds the commands constant over ``dt``, integrates the plant with fixed RK4 steps no
longer than ``sim.step``, advances the wind and returns the true state and the sensor samples
that fell due. A crash (elevation at or below the ground), a non-finite state, a line shorter
than the minimum or an elevation past the limit ends the run: :class:`SimulationEnded` carries
the reason and the last valid truth stays available as :attr:`Simulator.truth`.
"""

from __future__ import annotations

import math
from operator import itemgetter

import numpy as np

from . import model as m
from .errors import SimulationEnded
from .params import InitialState, SystemParams
from .records import builder
from .sensors import Measurements, SensorSuite
from .truth import Commands, Truth
from .wind import WindField

_make_truth = builder(Truth)
_aux_fields = itemgetter(
    m.A_FC,
    m.A_TAUT,
    m.A_TM,
    m.A_ALPHA,
    m.A_CL,
    m.A_CDEQ,
    m.A_WA,
    m.A_PSI,
    m.A_WX,
    m.A_WY,
    m.A_WZ,
    m.A_STL,
    m.A_STR,
    m.A_SPL,
    m.A_SPR,
)


def state_from_initial(init: InitialState) -> np.ndarray:
    """Plant state vector of an :class:`InitialState` (line taut: ``l = r``)."""
    x = np.zeros(m.N_STATE)
    x[m.TH], x[m.PH], x[m.R] = init.theta, init.phi, init.r
    x[m.THD], x[m.PHD], x[m.RD] = init.theta_dot, init.phi_dot, init.r_dot
    x[m.L], x[m.LD] = init.r, init.r_dot
    x[m.DM] = init.delta
    return x


class Simulator:
    """Deterministic simulation of ground unit, tether, wing and wind for a given seed.

    Parameters
    ----------
    params : SystemParams
    seed : int, optional
        Overrides ``params.sim.seed``.
    """

    def __init__(self, params: SystemParams | None = None, seed: int | None = None):
        self.params = params or SystemParams()
        self.packed = m.pack(self.params)
        p = self.params
        # Constants of step(), _truth() and _measure(), looked up once.
        self._limits = (p.sim.min_tether_length, p.sim.max_elevation)
        self._k_delta = p.actuator.k_delta
        self._z_an = p.sensors.anemometer.height
        self._frac = p.steering_drums.tension_fraction
        self._main_frac = 1.0 - 2.0 * p.steering_drums.tension_fraction
        self._seed = self.params.sim.seed if seed is None else seed
        self._aux = np.zeros(m.N_AUX)
        self._dt_cache = (math.nan, 1, math.nan)  # (dt, n, h) of the last step
        self.reset()

    # ----------------------------------------------------------------------------- life cycle
    def reset(
        self, initial: InitialState | np.ndarray | None = None, seed: int | None = None
    ) -> Truth:
        """Start again at ``initial`` (default ``params.sim.initial``) at ``t = 0``."""
        if seed is not None:
            self._seed = seed
        seq = np.random.SeedSequence(self._seed)
        wind_seq, sensor_seq = seq.spawn(2)
        self.wind = WindField(self.params.wind, np.random.default_rng(wind_seq))
        self.sensors = SensorSuite(self.params.sensors, sensor_seq)
        if initial is None:
            initial = self.params.sim.initial
        self.x = (
            state_from_initial(initial)
            if isinstance(initial, InitialState)
            else np.array(initial, dtype=np.float64)
        )
        if self.x.shape != (m.N_STATE,) or not np.all(np.isfinite(self.x)):
            raise ValueError(
                f"initial state must be {m.N_STATE} finite numbers {m.STATE_NAMES}, got {initial!r}"
            )
        self.t = 0.0
        self.ended: str | None = None
        self._evaluate(Commands())
        self.truth = self._truth()
        return self.truth

    def _evaluate(self, cmd: Commands) -> None:
        p, ta, tcl, tcd = self.packed
        xdot = np.empty(m.N_STATE)
        m.derivs(
            self.x,
            cmd.delta_ref,
            cmd.motor_torque,
            self.wind.vector,
            p,
            ta,
            tcl,
            tcd,
            xdot,
            self._aux,
        )

    def substeps(self, dt: float) -> tuple[int, float]:
        """Number and length of the RK4 steps that make up ``dt``."""
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"dt must be a positive finite time step [s], got {dt!r}")
        n = max(1, math.ceil(dt / self.params.sim.step - 1e-9))
        return n, dt / n

    def step(self, cmd: Commands, dt: float) -> tuple[Truth, Measurements]:
        """Advance by ``dt`` [s] with ``cmd`` held; return the truth and the new samples."""
        if self.ended is not None:
            raise SimulationEnded(self.ended, self.t)
        delta_ref, torque = cmd.delta_ref, cmd.motor_torque
        if not (math.isfinite(delta_ref) and math.isfinite(torque)):
            raise ValueError(f"commands must be finite, got {cmd!r}")
        last_dt, n, h = self._dt_cache
        if dt != last_dt:
            n, h = self.substeps(dt)
            self._dt_cache = (dt, n, h)
        w = self.wind.advance(self.t, dt)
        p, ta, tcl, tcd = self.packed
        min_r, max_theta = self._limits
        code = m.step(
            self.x, delta_ref, torque, w, p, ta, tcl, tcd, h, n, min_r, max_theta, self._aux
        )
        if code != m.OK:
            # The state is the last valid one, at the end of the last completed substep.
            self.t += self._aux[m.A_DONE] * h
            self.ended = m.STATUS_TEXT[code]
            self.truth = self._truth()
            raise SimulationEnded(self.ended, self.t + h)
        self.t += dt
        self.truth = tr = self._truth()
        return tr, self._measure()

    # ----------------------------------------------------------------------------- outputs
    def _truth(self) -> Truth:
        # Python floats from one tolist() each: indexing the arrays element by element and
        # computing with NumPy scalars costs more than the rest of this method.
        th, ph, r, thd, phd, rd, ll, ld, dm, dmd = self.x.tolist()
        f_c, taut, t_m, alpha, c_l, c_deq, w_a, psi, wx, wy, wz, t_l, t_r, p_l, p_r = _aux_fields(
            self._aux.tolist()
        )
        st, ct = math.sin(th), math.cos(th)
        sp, cp = math.sin(ph), math.cos(ph)
        k_delta = self._k_delta
        delta = k_delta * dm
        # Velocity in G: A_LG^T (r theta_dot, r cos(theta) phi_dot, -r_dot) (eqn:A_LG,
        # eqn:L_Vp), as frames.to_ground but without a call into compiled code.
        vn, ve, vd = r * thd, r * ct * phd, -rd
        # Positional, in field order (see Truth); _make_truth is Truth(...) without the cost
        # of a frozen dataclass's __init__ (kite_gu.core.records).
        return _make_truth(
            self.t,
            th,
            ph,
            r,
            thd,
            phd,
            rd,
            ll,
            ld,
            delta,
            k_delta * dmd,
            f_c,
            t_m,
            bool(taut),
            (r * cp * ct, r * sp * ct, r * st),
            (
                -cp * st * vn - sp * ve - cp * ct * vd,
                -sp * st * vn + cp * ve - sp * ct * vd,
                ct * vn - st * vd,
            ),
            (wx, wy, wz),
            m.wind_at(self._z_an, self.wind.vector),
            alpha,
            c_l,
            c_deq,
            w_a,
            psi,
            # delta > 0 is a shorter left line (paper, sec:SystemDescription).
            (ll - 0.5 * delta, ll + 0.5 * delta),
            self._frac * f_c,
            (t_l, t_r),
            (p_l, p_r),
        )

    def _measure(self) -> Measurements:
        tr = self.truth
        left, right = tr.steering_lengths
        ld = tr.reel_speed
        dd = 0.5 * tr.delta_dot
        return self.sensors.sample(
            self.t,
            tr.phi,
            tr.theta,
            (tr.line_released, left, right),
            (ld, ld - dd, ld + dd),
            self._main_frac * tr.line_force,
            tr.wind_at_anemometer,
        )

    @property
    def aux(self) -> dict[str, float]:
        """Named internals of the last evaluation (forces, coefficients, accelerations)."""
        return dict(zip(m.AUX_NAMES, self._aux.tolist(), strict=True))
