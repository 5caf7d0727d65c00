"""Nonlinear point-mass model of the tethered wing coupled to the three-drum ground unit.

The equations are the paper's ``eqn:EqnMot`` with the force ``F = F_g + F_a + F_c``:

* gravity ``eqn:APP_L_Fg`` with the wing mass plus a share of the line mass;
* aerodynamics ``eqn:APP_F_aero_general``: lift along ``e_L`` (``eqn:APP_L_e_L``) and drag along
  ``e_W`` (``eqn:APP_L_e_W``), roll ``psi = asin(delta/d_s)`` (``eqn:APP_psi_definition``), the
  angle ``eta`` of ``eqn:APP_eta_eq``, angle of attack ``alpha_0 + Delta_alpha`` from a table,
  and the line drag lumped into ``C_D,eq``;
* the tether force ``|F_c| e_D`` from the main drum: the line is straight and inextensible, so
  while it is taut ``r = l`` (line released) and ``(m + J/r_d^2) r_ddot = Q - T_m/r_d``, which
  makes ``|F_c| = Q - m r_ddot`` an output. When that force would be negative the line goes
  slack (``|F_c| = 0``) and kite and drum move on their own until the kite reaches the end of
  the released line again (a plastic impact that conserves momentum).

The steering actuator is the closed loop ``eqn:Actuation_dyn`` with position and rate limits;
the main motor has torque and power limits. Each steering motor holds its line's share of the
line force within its own torque and power limits; the line speeds these allow bound the
steering rate (docs/model.md, Steering motors).

Everything here is scalar ``math`` code compiled by numba: one kernel serves a single run
(:func:`step`) and a batch of scenarios (:func:`step_batch`, parallel over scenarios).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .frames import to_ground, to_local
from .params import SystemParams

# State vector layout.
TH, PH, R, THD, PHD, RD, L, LD, DM, DMD = range(10)
N_STATE = 10
STATE_NAMES = (
    "theta",
    "phi",
    "r",
    "theta_dot",
    "phi_dot",
    "r_dot",
    "l",
    "l_dot",
    "delta_m",
    "delta_m_dot",
)

# Parameter vector layout (see pack()).
(
    P_RHO,
    P_G,
    P_AREA,
    P_SPAN,
    P_MASS,
    P_ALPHA0,
    P_NLINES,
    P_DT,
    P_RHOT,
    P_CDL,
    P_FI,
    P_FG,
    P_OMEGA,
    P_ZETA,
    P_KDELTA,
    P_DMAX,
    P_DRATE,
    P_RD,
    P_J,
    P_TMAX,
    P_PMAX,
    P_FRIC,
    P_CD0,
    P_SRD,
    P_STMAX,
    P_SPMAX,
    P_SFRAC,
) = range(27)
N_PARAM = 27

# Wind vector layout: the wind at the kite is evaluated from these in the kernel.
(W_SPEED, W_ZREF, W_SHEAR, W_DIR, W_VEER, W_TU, W_TV, W_TW, W_ZMIN) = range(9)
N_WIND = 9

# Auxiliary outputs of an evaluation.
(
    A_FC,
    A_TAUT,
    A_TM,
    A_ALPHA,
    A_CL,
    A_CDEQ,
    A_WA,
    A_DALPHA,
    A_PSI,
    A_WX,
    A_WY,
    A_WZ,
    A_THDD,
    A_PHDD,
    A_RDD,
    A_LDD,
    A_WT1,
    A_WT3,
    A_FAN,
    A_FAE,
    A_FAD,
    A_MI,
    A_MG,
    A_DONE,
    A_STL,
    A_STR,
    A_SPL,
    A_SPR,
    A_SRATE,
) = range(29)
N_AUX = 29
AUX_NAMES = (
    "line_force",
    "taut",
    "motor_torque",
    "alpha",
    "c_l",
    "c_d_eq",
    "apparent_wind",
    "delta_alpha",
    "psi",
    "wind_x",
    "wind_y",
    "wind_z",
    "theta_ddot",
    "phi_ddot",
    "r_ddot",
    "l_ddot",
    "wt1",
    "wt3",
    "f_aero_n",
    "f_aero_e",
    "f_aero_d",
    "inertia_mass",
    "gravity_mass",
    "substeps_done",
    "steering_torque_left",
    "steering_torque_right",
    "steering_power_left",
    "steering_power_right",
    "steering_rate_limit",
)

# Status codes of a step.
OK, CRASH, NONFINITE, TOO_SHORT, ZENITH = range(5)
STATUS_TEXT = {
    CRASH: "crash: the elevation reached the ground (theta <= 0)",
    NONFINITE: "the state became non-finite",
    TOO_SHORT: "the tether is shorter than sim.min_tether_length",
    ZENITH: "the elevation passed sim.max_elevation (spherical coordinates singular)",
}

_SMALL = 1e-9


def pack(params: SystemParams) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Parameter vector and aerodynamic table ``(p, alpha, c_l, c_d)`` for the kernels."""
    w, t, e, a, d, s = (
        params.wing,
        params.tether,
        params.environment,
        params.actuator,
        params.main_drum,
        params.steering_drums,
    )
    p = np.zeros(N_PARAM)
    p[P_RHO], p[P_G] = e.air_density, e.gravity
    p[P_AREA], p[P_SPAN], p[P_MASS], p[P_ALPHA0] = w.area, w.span, w.mass, w.base_pitch
    p[P_NLINES], p[P_DT], p[P_RHOT], p[P_CDL] = t.n_lines, t.diameter, t.density, t.drag_coefficient
    p[P_FI], p[P_FG] = t.inertia_mass_fraction, t.gravity_mass_fraction
    p[P_OMEGA], p[P_ZETA], p[P_KDELTA] = a.omega_cl, a.zeta_cl, a.k_delta
    p[P_DMAX], p[P_DRATE] = a.delta_max, a.delta_rate_max
    p[P_RD], p[P_J], p[P_TMAX], p[P_PMAX], p[P_FRIC] = (
        d.radius,
        d.inertia,
        d.torque_max,
        d.power_max,
        d.friction,
    )
    p[P_CD0] = w.parasitic_drag
    p[P_SRD], p[P_STMAX], p[P_SPMAX], p[P_SFRAC] = (
        s.radius,
        s.torque_max,
        s.power_max,
        s.tension_fraction,
    )
    return (
        p,
        np.array(w.aero_alpha, dtype=np.float64),
        np.array(w.aero_cl, dtype=np.float64),
        np.array(w.aero_cd, dtype=np.float64),
    )


@njit(cache=True)
def wind_at(z, w):
    """Wind velocity in G at height ``z`` from the wind vector ``w`` (shear, veer,
    turbulence)."""
    zz = max(z, w[W_ZMIN])
    speed = w[W_SPEED] * (zz / w[W_ZREF]) ** w[W_SHEAR]
    direction = w[W_DIR] + w[W_VEER] * (z - w[W_ZREF])
    c, s = math.cos(direction), math.sin(direction)
    u = speed * (1.0 + w[W_TU])
    v = speed * w[W_TV]
    return c * u - s * v, s * u + c * v, speed * w[W_TW]


@njit(cache=True)
def _limit(torque, omega, torque_max, power_max):
    """``torque`` clipped to ``|torque| <= torque_max`` and ``|torque omega| <= power_max``."""
    t = min(max(torque, -torque_max), torque_max)
    omega = abs(omega)
    if omega * abs(t) > power_max:
        t = math.copysign(power_max / omega, t)
    return t


@njit(cache=True)
def limit_torque(torque_cmd, l_dot, p):
    """Main motor torque after the torque and power limits [N m]."""
    return _limit(torque_cmd, l_dot / p[P_RD], p[P_TMAX], p[P_PMAX])


@njit(cache=True)
def steering_rate_limit(line_force, l_dot, p):
    """Largest ``|d delta_m / dt|`` the actuator and both steering motors allow [m/s].

    Each steering line carries ``tension_fraction F_c`` and runs at ``l_dot -+ delta_dot / 2``
    (left, right), so a motor at its power limit moves its line at most at
    ``v_p = P_max / (tension_fraction F_c)``, and both lines stay within ``v_p`` while
    ``|delta_dot| <= 2 (v_p - |l_dot|)`` (0 if the main line alone runs faster than ``v_p``).
    A load torque ``tension_fraction F_c r_s`` above the torque limit cannot be held at any
    speed: 0. The result is the smaller of this and ``actuator.delta_rate_max``.
    """
    rate = p[P_DRATE]
    tension = p[P_SFRAC] * line_force
    if tension > 0.0:
        if tension * p[P_SRD] > p[P_STMAX]:
            return 0.0
        v_p = p[P_SPMAX] / tension
        rate = min(rate, max(0.0, 2.0 * (v_p - abs(l_dot))) / p[P_KDELTA])
    return rate


@njit(cache=True)
def derivs(x, delta_ref, torque_cmd, w, p, tab_a, tab_cl, tab_cd, xdot, aux):
    """Time derivative of the state ``x`` into ``xdot``; forces and internals into ``aux``."""
    th, ph, r = x[TH], x[PH], x[R]
    thd, phd, rd = x[THD], x[PHD], x[RD]
    st, ct = math.sin(th), math.cos(th)

    # Masses: the wing plus shares of the line mass (docs/model.md).
    m_line = p[P_NLINES] * p[P_RHOT] * math.pi * p[P_DT] ** 2 / 4.0 * r
    m_i = p[P_MASS] + p[P_FI] * m_line
    m_g = p[P_MASS] + p[P_FG] * m_line

    # Apparent wind W_a = W - v_p in L (eqn:WapparentDefinition, eqn:L_Vp).
    wx, wy, wz = wind_at(r * st, w)
    wn, we, wd = to_local(th, ph, wx, wy, wz)
    an = wn - r * thd
    ae = we - r * ct * phd
    ad = wd + rd
    wt3 = -ad  # radially outward component
    wt1 = math.sqrt(an * an + ae * ae)
    if wt1 < _SMALL:
        wt1 = _SMALL
    e1n, e1e = an / wt1, ae / wt1  # e_1: tangent-plane direction of W_a; e_2 = e_3 x e_1
    e2n, e2e = e1e, -e1n
    wa2 = wt1 * wt1 + wt3 * wt3
    dalpha = math.atan2(wt3, wt1)
    sd, cd = math.sin(dalpha), math.cos(dalpha)

    # Roll from the steering input (eqn:APP_psi_definition) and eta (eqn:APP_eta_eq).
    delta = p[P_KDELTA] * x[DM]
    psi = math.asin(min(max(delta / p[P_SPAN], -1.0), 1.0))
    spsi, cpsi = math.sin(psi), math.cos(psi)
    seta = min(max(math.tan(dalpha) * math.tan(psi), -1.0), 1.0)
    ceta = math.sqrt(1.0 - seta * seta)

    # Lift and drag directions in the basis (e_1, e_2, e_3 = -e_D) (eqn:APP_L_e_L, eqn:APP_L_e_W).
    l1 = -sd * cpsi * ceta
    l2 = cd * spsi + sd * cpsi * seta
    l3 = cd * cpsi * ceta
    ln = math.sqrt(l1 * l1 + l2 * l2 + l3 * l3)
    l1, l2, l3 = l1 / ln, l2 / ln, l3 / ln

    alpha = p[P_ALPHA0] + dalpha
    c_l = np.interp(alpha, tab_a, tab_cl)
    c_d = np.interp(alpha, tab_a, tab_cd) + p[P_CD0]
    c_deq = c_d + p[P_NLINES] * p[P_CDL] * r * p[P_DT] * cd / (4.0 * p[P_AREA])
    q = 0.5 * p[P_RHO] * p[P_AREA] * wa2
    f1 = q * (c_l * l1 + c_deq * cd)
    f2 = q * c_l * l2
    f3 = q * (c_l * l3 + c_deq * sd)
    fan = f1 * e1n + f2 * e2n
    fae = f1 * e1e + f2 * e2e
    fad = -f3

    # Total force without the tether, in L (gravity eqn:APP_L_Fg).
    g = p[P_G]
    fn = fan - m_g * g * ct
    fe = fae
    fd = fad + m_g * g * st

    # eqn:EqnMot, angular part (the tether force is along e_D and does not enter).
    thdd = fn / (r * m_i) - st * ct * phd * phd - 2.0 * thd * rd / r
    phdd = fe / (r * m_i * ct) + 2.0 * (st / ct) * thd * phd - 2.0 * phd * rd / r

    # Radial part coupled with the main drum; motor torque T_m > 0 pulls the line in.
    q_out = -fd + m_i * (r * thd * thd + r * ct * ct * phd * phd)
    m_d = p[P_J] / (p[P_RD] * p[P_RD])
    t_m = limit_torque(torque_cmd, x[LD], p)
    drum_force = t_m / p[P_RD] + p[P_FRIC] / (p[P_RD] * p[P_RD]) * x[LD]
    taut = 0.0
    f_c = 0.0
    rdd = 0.0
    ldd = 0.0
    if r >= x[L] - 1e-9:
        rdd = (q_out - drum_force) / (m_i + m_d)
        f_c = q_out - m_i * rdd
        if f_c >= 0.0:
            taut = 1.0
            ldd = rdd
    if taut == 0.0:
        f_c = 0.0
        rdd = q_out / m_i
        ldd = -drum_force / m_d

    # Steering motors: each holds the load torque tension_fraction F_c r_s of its line
    # (> 0 pulls in, as T_m) within its torque and power limits; its drum turns at the pull-in
    # speed -(l_dot -+ delta_dot / 2) / r_s (left, right; delta > 0 is a shorter left line).
    # The power it delivers to the line is torque times that speed.
    r_s = p[P_SRD]
    t_s = p[P_SFRAC] * f_c * r_s
    half_rate = 0.5 * p[P_KDELTA] * x[DMD]
    om_l = -(x[LD] - half_rate) / r_s
    om_r = -(x[LD] + half_rate) / r_s
    t_l = _limit(t_s, om_l, p[P_STMAX], p[P_SPMAX])
    t_r = _limit(t_s, om_r, p[P_STMAX], p[P_SPMAX])

    # Steering actuator (eqn:Actuation_dyn) with position and rate limits; the rate limit is
    # the one the steering motors allow.
    om, dmax = p[P_OMEGA], p[P_DMAX]
    rate = steering_rate_limit(f_c, x[LD], p)
    ref = min(max(delta_ref, -dmax), dmax) / p[P_KDELTA]
    dmdd = om * om * (ref - x[DM]) - 2.0 * p[P_ZETA] * om * x[DMD]
    if (x[DMD] >= rate and dmdd > 0.0) or (x[DMD] <= -rate and dmdd < 0.0):
        dmdd = 0.0

    xdot[TH], xdot[PH], xdot[R] = thd, phd, rd
    xdot[THD], xdot[PHD], xdot[RD] = thdd, phdd, rdd
    xdot[L], xdot[LD] = x[LD], ldd
    xdot[DM], xdot[DMD] = x[DMD], dmdd

    aux[A_FC], aux[A_TAUT], aux[A_TM] = f_c, taut, t_m
    aux[A_ALPHA], aux[A_CL], aux[A_CDEQ] = alpha, c_l, c_deq
    aux[A_WA], aux[A_DALPHA], aux[A_PSI] = math.sqrt(wa2), dalpha, psi
    aux[A_WX], aux[A_WY], aux[A_WZ] = wx, wy, wz
    aux[A_THDD], aux[A_PHDD], aux[A_RDD], aux[A_LDD] = thdd, phdd, rdd, ldd
    aux[A_WT1], aux[A_WT3] = wt1, wt3
    aux[A_FAN], aux[A_FAE], aux[A_FAD] = fan, fae, fad
    aux[A_MI], aux[A_MG] = m_i, m_g
    aux[A_STL], aux[A_STR] = t_l, t_r
    aux[A_SPL], aux[A_SPR] = t_l * om_l, t_r * om_r
    aux[A_SRATE] = rate


@njit(cache=True)
def _project(x, p, rate):
    """Enforce the hard constraints after an integration step (``rate``: the steering rate
    limit, from the step's last evaluation)."""
    dmax = p[P_DMAX] / p[P_KDELTA]
    if x[DM] > dmax:
        x[DM] = dmax
        x[DMD] = min(x[DMD], 0.0)
    elif x[DM] < -dmax:
        x[DM] = -dmax
        x[DMD] = max(x[DMD], 0.0)
    x[DMD] = min(max(x[DMD], -rate), rate)
    if x[R] > x[L]:
        # The kite reached the end of the released line: plastic impact, momentum conserved.
        r = x[R]
        m_line = p[P_NLINES] * p[P_RHOT] * math.pi * p[P_DT] ** 2 / 4.0 * r
        m_i = p[P_MASS] + p[P_FI] * m_line
        m_d = p[P_J] / (p[P_RD] * p[P_RD])
        x[R] = x[L]
        if x[RD] > x[LD]:
            v = (m_i * x[RD] + m_d * x[LD]) / (m_i + m_d)
            x[RD] = v
            x[LD] = v


@njit(cache=True)
def _status(x, min_r, max_theta):
    for i in range(N_STATE):
        if not math.isfinite(x[i]):
            return NONFINITE
    if x[TH] <= 0.0:
        return CRASH
    if x[TH] >= max_theta:
        return ZENITH
    if x[L] < min_r:
        return TOO_SHORT
    return OK


@njit(cache=True)
def _rk4(x, delta_ref, torque_cmd, w, p, ta, tcl, tcd, h, k1, k2, k3, k4, xt, aux):
    derivs(x, delta_ref, torque_cmd, w, p, ta, tcl, tcd, k1, aux)
    for i in range(N_STATE):
        xt[i] = x[i] + 0.5 * h * k1[i]
    derivs(xt, delta_ref, torque_cmd, w, p, ta, tcl, tcd, k2, aux)
    for i in range(N_STATE):
        xt[i] = x[i] + 0.5 * h * k2[i]
    derivs(xt, delta_ref, torque_cmd, w, p, ta, tcl, tcd, k3, aux)
    for i in range(N_STATE):
        xt[i] = x[i] + h * k3[i]
    derivs(xt, delta_ref, torque_cmd, w, p, ta, tcl, tcd, k4, aux)
    for i in range(N_STATE):
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True)
def step(x, delta_ref, torque_cmd, w, p, ta, tcl, tcd, h, n_sub, min_r, max_theta, aux):
    """Advance ``x`` in place by ``n_sub`` RK4 steps of ``h`` with inputs held constant.

    ``aux`` receives the forces and internals at the final state. Returns a status code; on a
    code other than ``OK`` the state is the last one that was still valid.
    """
    k1 = np.empty(N_STATE)
    k2 = np.empty(N_STATE)
    k3 = np.empty(N_STATE)
    k4 = np.empty(N_STATE)
    xt = np.empty(N_STATE)
    last = x.copy()
    for k in range(n_sub):
        last[:] = x
        _rk4(x, delta_ref, torque_cmd, w, p, ta, tcl, tcd, h, k1, k2, k3, k4, xt, aux)
        _project(x, p, aux[A_SRATE])
        code = _status(x, min_r, max_theta)
        if code != OK:
            x[:] = last
            derivs(x, delta_ref, torque_cmd, w, p, ta, tcl, tcd, k1, aux)
            aux[A_DONE] = k
            return code
    derivs(x, delta_ref, torque_cmd, w, p, ta, tcl, tcd, k1, aux)
    aux[A_DONE] = n_sub
    return OK


@njit(cache=True, parallel=True)
def step_batch(
    xs, delta_ref, torque_cmd, ws, p, ta, tcl, tcd, h, n_sub, min_r, max_theta, auxs, status
):
    """:func:`step` for many scenarios at once (rows of ``xs``/``ws``/``auxs``), in parallel.

    Rows whose ``status`` is already not ``OK`` are left alone.
    """
    for i in prange(xs.shape[0]):
        if status[i] == OK:
            status[i] = step(
                xs[i],
                delta_ref[i],
                torque_cmd[i],
                ws[i],
                p,
                ta,
                tcl,
                tcd,
                h,
                n_sub,
                min_r,
                max_theta,
                auxs[i],
            )


def evaluate(
    x: np.ndarray,
    delta_ref: float,
    torque_cmd: float,
    w: np.ndarray,
    packed: tuple[np.ndarray, ...],
) -> tuple[np.ndarray, np.ndarray]:
    """``(xdot, aux)`` of the state ``x`` (for analysis and tests)."""
    p, ta, tcl, tcd = packed
    xdot = np.empty(N_STATE)
    aux = np.empty(N_AUX)
    derivs(
        np.asarray(x, dtype=np.float64),
        float(delta_ref),
        float(torque_cmd),
        np.asarray(w, dtype=np.float64),
        p,
        ta,
        tcl,
        tcd,
        xdot,
        aux,
    )
    return xdot, aux


def kite_velocity_ground(x: np.ndarray) -> tuple[float, float, float]:
    """Kite velocity in G from the state [m/s]."""
    th, ph, r = x[TH], x[PH], x[R]
    return to_ground(th, ph, r * x[THD], r * math.cos(th) * x[PHD], -x[RD])
