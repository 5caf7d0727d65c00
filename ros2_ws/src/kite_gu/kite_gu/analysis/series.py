"""One recorded run as time series on one timeline, and its per-cycle metrics.

:func:`load_run` reads a bag (:mod:`.rawbag`) and joins the topics by stamp:

- the *state* (true angles, length, force, power) from ``/sim/state`` (source ``truth``), or,
  in a bag without the simulator's truth (a hardware run), from the ground unit's sensors
  ``/gu/line_angles``, ``/gu/drums`` and ``/gu/main_drum_cmd`` (source ``sensors``);
- the phase and ``theta_ref`` from ``/controller/state`` at the same stamps (as
  ``kite_gu.apps.bag_metrics`` always did: the timeline is the stamps both have); without it the
  phase comes from the latched ``/controller/phase`` by log time and ``theta_ref`` from the
  run's parameters;
- ``gamma``, ``gamma_r`` and the estimates from ``/estimator/estimate``; the wind at the wing
  from ``/sim/wind``; the ground anemometer ``/gu/wind`` (10 Hz) held onto the timeline and,
  separately, at its own rate with its one-minute average.

The per-cycle metrics are :func:`kite_gu.core.metrics.cycle_metrics` of these series, the same
function the in-process runner uses. :data:`PRODUCTS` names what the analysis makes and which
topics each needs; :attr:`Run.unavailable` says, per product, what is missing.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kite_gu.core import laws
from kite_gu.core.control import PHASES
from kite_gu.core.metrics import CycleMetrics, cycle_metrics
from kite_gu.core.params import SystemParams, load_params
from kite_gu.ros import interface as itf

from . import rawbag

SIM_STATE, SIM_WIND, CONTROLLER_STATE, PHASE = (
    itf.SIM_STATE,
    itf.SIM_WIND,
    itf.CONTROLLER_STATE,
    itf.PHASE,
)
ESTIMATE, GU_WIND, DIAGNOSTICS = itf.ESTIMATE, itf.WIND, itf.DIAGNOSTICS
LINE_ANGLES, DRUMS, MAIN_DRUM_CMD = itf.LINE_ANGLES, itf.DRUMS, itf.MAIN_DRUM_CMD

#: Columns of :attr:`Run.series` and of ``series.csv``: name, unit, meaning, topic.
SERIES_COLUMNS: tuple[tuple[str, str, str, str], ...] = (
    ("t", "s", "stamp of the sample (sim time, or the driver's clock)", "timeline"),
    ("phase", "-", "phase name: traction, transition, retraction, safe, done", "controller"),
    ("phase_code", "-", "index of the phase in control.PHASES", "controller"),
    (
        "mode",
        "-",
        "controller mode, e.g. figure_eight (mode_code; earlier bags: frame_id)",
        CONTROLLER_STATE,
    ),
    ("cycle", "-", "power cycles the controller has completed", CONTROLLER_STATE),
    ("theta", "rad", "elevation of the wing", "state"),
    ("phi", "rad", "azimuth of the wing", "state"),
    ("r", "m", "line length (wing distance)", "state"),
    ("theta_dot", "rad/s", "elevation rate", SIM_STATE),
    ("phi_dot", "rad/s", "azimuth rate", SIM_STATE),
    ("r_dot", "m/s", "rate of r (> 0 reeling out)", "state"),
    ("line_released", "m", "line released from the main drum", "state"),
    ("reel_speed", "m/s", "reel-out speed of the main drum (> 0 paying out)", "state"),
    ("force", "N", "line force (truth, or the load cell)", "state"),
    ("motor_torque", "N m", "main motor torque, > 0 pulls in (applied; sensors: command)", "state"),
    ("power", "W", "mechanical power at the drum T_m l_dot / r_d, > 0 generated", "state"),
    ("delta", "m", "steering input delta", SIM_STATE),
    ("apparent_wind", "m/s", "apparent wind speed at the wing", SIM_STATE),
    ("angle_of_attack", "rad", "angle of attack", SIM_STATE),
    ("c_l", "-", "lift coefficient C_L", SIM_STATE),
    ("e_eq", "-", "equivalent efficiency E_eq = C_L / C_D,eq", SIM_STATE),
    ("taut", "-", "1 when the line is taut, else 0", SIM_STATE),
    ("x", "m", "wing position in G, towards e_x (eqn:WingPos, from theta, phi, r)", "state"),
    ("y", "m", "wing position in G, towards e_y", "state"),
    ("z", "m", "wing height above the ground unit", "state"),
    ("delta_ref", "m", "steering reference", CONTROLLER_STATE),
    ("theta_ref", "rad", "elevation reference (parameter when not recorded)", CONTROLLER_STATE),
    (
        "gamma_ref",
        "rad",
        "reference of the active velocity-angle loop (NaN if none)",
        CONTROLLER_STATE,
    ),
    ("target_azimuth", "rad", "active guidance target azimuth (NaN if none)", CONTROLLER_STATE),
    ("target_elevation", "rad", "active guidance target elevation (NaN if none)", CONTROLLER_STATE),
    ("side", "-", "retraction side, +1 left, -1 right", CONTROLLER_STATE),
    (
        "reel_in_speed",
        "m/s",
        "retraction reel-in speed scheduled by the supervisor, > 0 (NaN if not recorded)",
        CONTROLLER_STATE,
    ),
    ("theta_est", "rad", "estimated elevation", ESTIMATE),
    ("phi_est", "rad", "estimated azimuth", ESTIMATE),
    ("r_est", "m", "estimated line length", ESTIMATE),
    ("gamma", "rad", "estimated velocity angle (eqn:Gamma)", ESTIMATE),
    ("gamma_r", "rad", "estimated regularized velocity angle (eqn:Gamma_reg)", ESTIMATE),
    ("regularization_c", "1/s", "c of eqn:Gamma_reg", ESTIMATE),
    ("phi_w_est", "rad", "estimated wind direction (selected source)", ESTIMATE),
    ("wind_x", "m/s", "true wind at the wing, towards e_x", SIM_WIND),
    ("wind_y", "m/s", "true wind at the wing, towards e_y", SIM_WIND),
    ("wind_z", "m/s", "true wind at the wing, upwards", SIM_WIND),
    ("phi_w", "rad", "wind direction for the metrics (see docs/analysis.md)", SIM_WIND),
    ("wind_speed", "m/s", "true horizontal wind speed at the wing", SIM_WIND),
    ("wind_radial", "m/s", "true wind along the line W^r = W . e_r (eqn:CWTFmodel)", SIM_WIND),
    ("ground_wind_x", "m/s", "ground anemometer wind towards e_x, last sample held", GU_WIND),
    ("ground_wind_y", "m/s", "ground anemometer wind towards e_y, last sample held", GU_WIND),
    ("ground_wind_radial", "m/s", "anemometer wind along the line (the paper's W^r)", GU_WIND),
    (
        "force_model",
        "N",
        "eqn:CWTFmodel with the anemometer wind (the paper's comparison)",
        GU_WIND,
    ),
    ("power_model", "W", "force_model * reel_speed", GU_WIND),
    ("force_model_fit", "N", "force_model with Ccal fitted to this run (see force_fit)", GU_WIND),
    ("power_model_fit", "W", "force_model_fit * reel_speed", GU_WIND),
    ("force_model_truth", "N", "eqn:CWTFmodel with the true wind at the wing", SIM_WIND),
)
SERIES_UNITS = {name: unit for name, unit, _, _ in SERIES_COLUMNS}
TEXT_COLUMNS = ("phase", "mode")

#: Columns of :attr:`Run.ground_wind` and of ``ground_wind.csv``.
GROUND_WIND_COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("t", "s", "stamp of the anemometer sample"),
    ("wind_x", "m/s", "wind towards e_x"),
    ("wind_y", "m/s", "wind towards e_y"),
    ("speed", "m/s", "horizontal wind speed"),
    ("direction", "rad", "direction the wind blows towards, atan2(wind_y, wind_x)"),
    ("speed_1min", "m/s", "mean speed of the samples of the last 60 s (t - 60, t]"),
)
WIND_AVERAGE_S = 60.0

#: What the analysis makes, and a short description of what each needs.
PRODUCTS = {
    "metrics": "a state source and a phase source",
    "path": "a state source and a phase source",
    "angles": "a state source",
    "gamma": f"{ESTIMATE}, a phase source and a traction-to-retraction transition",
    "force_model": f"a state source and {GU_WIND}",
    "length": "a state source",
    "ground_wind": GU_WIND,
    "path3d": "a state source",
    "energy": "per-cycle metrics with at least one cycle",
}
STATE_NEEDS = f"{SIM_STATE} (or {LINE_ANGLES} and {DRUMS})"
PHASE_NEEDS = f"{CONTROLLER_STATE} (or {PHASE})"

_TOPICS = (
    SIM_STATE,
    SIM_WIND,
    CONTROLLER_STATE,
    PHASE,
    ESTIMATE,
    GU_WIND,
    LINE_ANGLES,
    DRUMS,
    MAIN_DRUM_CMD,
    DIAGNOSTICS,
)


@dataclass
class Run:
    """One run read from its bag (see the module docstring)."""

    path: Path
    source: str
    """``truth`` (``/sim/state``), ``sensors`` (``/gu/*``) or ``""`` (no state)"""
    series: dict[str, np.ndarray]
    ground_wind: dict[str, np.ndarray]
    cycles: list[CycleMetrics]
    params: SystemParams
    params_source: str
    topics: dict[str, str]
    counts: dict[str, int]
    unavailable: dict[str, str] = field(default_factory=dict)
    """product -> why it cannot be made (naming the missing topics)"""
    notes: list[str] = field(default_factory=list)
    diagnostics: dict[str, str] = field(default_factory=dict)
    truncated: str = ""
    force_fit: dict = field(default_factory=dict)
    """``Ccal`` of ``eqn:CWTFmodel`` fitted to the run (:func:`fit_force_model`)"""
    read_time_s: float = 0.0
    namespace: str = "/"
    """the ground unit's namespace in the bag (its topics are named without it here)"""

    @property
    def name(self) -> str:
        p = self.path
        return p.parent.name if p.name == "bag" and p.parent.name else p.stem

    @property
    def ccal(self) -> float:
        """``Ccal`` of ``eqn:CWTFmodel`` from the estimator's ``rho, A, C_L, E_eq`` [kg/m]."""
        return self.params.estimator.traction_coefficient()

    def available(self, product: str) -> bool:
        return product not in self.unavailable


def _choose(have: set[str]) -> set[str]:
    """Topics to read: the truth when there is one, else the sensors."""
    want = {CONTROLLER_STATE, PHASE, ESTIMATE, GU_WIND, DIAGNOSTICS, SIM_WIND}
    if SIM_STATE in have:
        want.add(SIM_STATE)
    else:
        want |= {LINE_ANGLES, DRUMS, MAIN_DRUM_CMD}
    return want & have


def _unique_last(stamps: np.ndarray) -> np.ndarray:
    """Indices that sort ``stamps`` with one entry per stamp (the last message of a stamp,
    as a dict keyed by stamp keeps)."""
    order = np.argsort(stamps, kind="stable")
    s = stamps[order]
    last = np.ones(s.size, dtype=bool)
    last[:-1] = s[1:] != s[:-1]
    return order[last]


def _at(base: np.ndarray, stamps: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``values`` at the ``base`` stamps where ``stamps`` has them, NaN elsewhere."""
    idx = _unique_last(stamps)
    s, v = stamps[idx], values[idx]
    out = np.full((base.size, *v.shape[1:]), np.nan)
    if s.size == 0:
        return out
    j = np.clip(np.searchsorted(s, base), 0, s.size - 1)
    hit = s[j] == base
    out[hit] = v[j[hit]]
    return out


def _held(base: np.ndarray, stamps: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The last of ``values`` stamped at or before each ``base`` stamp (NaN before the first)."""
    idx = _unique_last(stamps)
    s, v = stamps[idx], values[idx]
    out = np.full((base.size, *v.shape[1:]), np.nan)
    if s.size == 0:
        return out
    j = np.searchsorted(s, base, side="right") - 1
    ok = j >= 0
    out[ok] = v[j[ok]]
    return out


def _ffill(a: np.ndarray, first: float) -> np.ndarray:
    """NaN replaced by the last finite value before it (``first`` before any)."""
    ok = np.isfinite(a)
    idx = np.where(ok, np.arange(a.size), -1)
    np.maximum.accumulate(idx, out=idx)
    return np.where(idx >= 0, a[np.maximum(idx, 0)], first)


def _read_layout(topic: str, msgs: list, names: tuple[str, ...], notes: list[str]) -> rawbag.Joints:
    """A JointState ``topic`` with the columns ``names`` (:func:`.rawbag.read_joints_by_name`:
    a bag of an earlier layout read by name), with a note naming the columns it lacks."""
    joints, missing = rawbag.read_joints_by_name(msgs, names)
    if missing:
        notes.append(f"{topic}: an earlier layout; {', '.join(missing)} not recorded (NaN)")
    return joints


def radial_wind(theta, phi, wx, wy, wz=0.0):
    """Wind along the line ``W^r = W . e_r`` with ``e_r`` of ``eqn:WingPos`` [m/s]."""
    ct = np.cos(theta)
    return (wx * np.cos(phi) + wy * np.sin(phi)) * ct + wz * np.sin(theta)


def moving_average(t: np.ndarray, v: np.ndarray, window: float) -> np.ndarray:
    """Mean of the samples of ``v`` in ``(t - window, t]`` at each sample (trailing)."""
    if t.size == 0:
        return v.copy()
    c = np.concatenate(([0.0], np.cumsum(v)))
    lo = np.searchsorted(t, t - window, side="right")
    hi = np.arange(1, t.size + 1)
    return (c[hi] - c[lo]) / (hi - lo)


def fit_force_model(s: dict[str, np.ndarray], ccal: float) -> dict:
    """Fit ``Ccal`` of ``eqn:CWTFmodel`` to the run, as the paper estimated ``C_L`` and
    ``E_eq`` "using a fraction of the data set" (``fig:Exp_PwrCycle_wCWTF``).

    The traction samples (with the anemometer's wind) are split in time: on the first half,
    ``Ccal`` by least squares of ``F = Ccal (W^r - l_dot)^2``; on the second half (held out),
    the mean model force over the mean measured force, with the fitted and with the
    parameters' ``ccal``. Sets ``force_model_fit`` and ``power_model_fit`` in ``s``; returns
    ``{}`` with fewer than 20 usable samples.
    """
    u = s["ground_wind_radial"] - s["reel_speed"]
    idx = np.flatnonzero((s["phase"] == "traction") & np.isfinite(u) & np.isfinite(s["force"]))
    if idx.size < 20:
        return {}
    fi, ho = idx[: idx.size // 2], idx[idx.size // 2 :]
    x = u[fi] ** 2
    fit = float(np.sum(s["force"][fi] * x) / np.sum(x * x))
    s["force_model_fit"] = laws.traction_force(fit, s["ground_wind_radial"], s["reel_speed"])
    s["power_model_fit"] = s["force_model_fit"] * s["reel_speed"]
    measured = float(np.mean(s["force"][ho]))
    return {
        "ccal_fit_kg_per_m": fit,
        "ccal_params_kg_per_m": ccal,
        "fit_window_s": [float(s["t"][fi[0]]), float(s["t"][fi[-1]])],
        "fit_samples": int(fi.size),
        "held_out_window_s": [float(s["t"][ho[0]]), float(s["t"][ho[-1]])],
        "held_out_mean_force_N": measured,
        "held_out_model_over_measured_fit": float(np.mean(s["force_model_fit"][ho])) / measured,
        "held_out_model_over_measured_params": float(np.mean(s["force_model"][ho])) / measured,
    }


def _params(path: Path, params_file: str | Path | None) -> tuple[SystemParams, str]:
    if params_file is not None:
        return load_params(params_file), str(params_file)
    base = path if path.is_dir() else path.parent
    for cand in (base.parent / "params.yaml", base / "params.yaml"):
        if cand.is_file():
            return load_params(cand), str(cand)
    return SystemParams(), "defaults (no params.yaml beside the bag)"


def _sim_diagnostics(raw: rawbag.RawBag) -> dict[str, str]:
    msgtype = raw.topics.get(DIAGNOSTICS, "diagnostic_msgs/msg/DiagnosticArray")
    own = itf.status_name("sim_node", raw.namespace)  # of this unit, not another's
    for _, data in reversed(raw.messages.get(DIAGNOSTICS, [])):
        try:
            msg = rawbag.decode(msgtype, data)
        except Exception:  # noqa: BLE001 - a damaged diagnostics message is skipped
            continue
        for st in msg.status:
            if st.name == own:
                return {kv.key: kv.value for kv in st.values}
    return {}


def load_run(
    path: str | Path,
    params_file: str | Path | None = None,
    require: tuple[str, ...] = (),
    allow_truncated: bool = True,
    namespace: str | None = None,
) -> Run:
    """Read a bag into a :class:`Run`.

    Parameters
    ----------
    path : str or Path
        bag directory or ``.mcap`` file
    params_file : str or Path, optional
        the run's parameters (default: ``params.yaml`` beside the bag, as
        ``scripts/full_cycle.sh`` leaves it, else the defaults)
    require : tuple of str
        topics without which to raise ``KeyError`` (naming them) instead of analysing less
    allow_truncated : bool
        scan a bag that cannot be opened (default) instead of raising
    namespace : str, optional
        the namespace of the ground unit to read (default: the one the bag's topics are under;
        a bag of several units needs it, :class:`.rawbag.UnitNames`)

    Raises
    ------
    rawbag.NotABagError, kite_gu.bag.BagError
        not a bag, or unreadable
    KeyError
        a topic of ``require`` is missing
    """
    t_start = time.perf_counter()
    path = Path(path)
    raw = rawbag.read_raw(
        path, _choose, _TOPICS, allow_truncated=allow_truncated, namespace=namespace
    )
    have = {t for t in raw.topics if raw.counts.get(t, 0) > 0}
    if missing := [t for t in require if t not in have]:
        raise KeyError(f"{path}: the bag has no {', '.join(missing)}")
    params, params_source = _params(path, params_file)
    notes: list[str] = []
    unavailable: dict[str, str] = {}
    msgs = raw.messages

    # --- the state and the timeline -----------------------------------------------------
    ctrl = (
        _read_layout(CONTROLLER_STATE, msgs.pop(CONTROLLER_STATE), itf.CONTROLLER_NAMES, notes)
        if CONTROLLER_STATE in have
        else None
    )
    source = ""
    if SIM_STATE in have:
        source = "truth"
        st = rawbag.read_joints(msgs.pop(SIM_STATE), itf.SIM_STATE_NAMES)
        base = st.stamp_ns[_unique_last(st.stamp_ns)]
    elif LINE_ANGLES in have and DRUMS in have:
        source = "sensors"
        ang = rawbag.read_joints(msgs.pop(LINE_ANGLES), itf.LINE_ANGLE_NAMES)
        drm = rawbag.read_joints(msgs.pop(DRUMS), itf.DRUM_NAMES)
        base = np.intersect1d(ang.stamp_ns, drm.stamp_ns)
        notes.append(
            f"no {SIM_STATE}: angles, length, force and power are the ground unit's sensors "
            f"({LINE_ANGLES}, {DRUMS}); the power uses the commanded torque of {MAIN_DRUM_CMD}"
        )
    else:
        base = np.zeros(0, dtype=np.int64)
        why = f"no state: needs {STATE_NEEDS}"
        for prod in PRODUCTS:
            if prod != "ground_wind":
                unavailable[prod] = why
    if ctrl is not None and source:
        base = np.intersect1d(base, ctrl.stamp_ns)
    n = base.size
    t = base.astype(float) * 1e-9
    nan = np.full(n, np.nan)
    s: dict[str, np.ndarray] = {name: nan.copy() for name, *_ in SERIES_COLUMNS}
    s["t"] = t
    s["mode"] = np.full(n, "", dtype=object)

    if source == "truth":
        pv = _at(base, st.stamp_ns, np.hstack([st.position, st.velocity[:, :5]]))
        for i, name in enumerate(
            (
                "theta",
                "phi",
                "r",
                "line_released",
                "delta",
                "force",
                "motor_torque",
                "power",
                "apparent_wind",
                "angle_of_attack",
                "c_l",
                "e_eq",
                "taut",
                "theta_dot",
                "phi_dot",
                "r_dot",
                "reel_speed",
            )
        ):
            s[name] = pv[:, i]
        if st.skipped:
            notes.append(f"{SIM_STATE}: {st.skipped} messages with other joint names skipped")
    elif source == "sensors":
        a = _at(base, ang.stamp_ns, ang.position)
        d = _at(base, drm.stamp_ns, np.hstack([drm.position[:, :1], drm.velocity[:, :1],
                                               drm.effort[:, :1]]))  # fmt: skip
        s["phi"], s["theta"] = a[:, 0], a[:, 1]
        s["r"] = s["line_released"] = d[:, 0]
        s["r_dot"] = s["reel_speed"] = d[:, 1]
        s["force"] = d[:, 2]
        if MAIN_DRUM_CMD in have:
            cmd = rawbag.read_joints(msgs.pop(MAIN_DRUM_CMD), itf.MAIN_DRUM_NAMES)
            s["motor_torque"] = _at(base, cmd.stamp_ns, cmd.effort[:, 0])
            s["power"] = s["motor_torque"] * s["reel_speed"] / params.main_drum.radius
        else:
            unavailable["energy"] = f"no {MAIN_DRUM_CMD}: no motor torque, so no power"
    if source:
        ct = np.cos(s["theta"])
        s["x"] = s["r"] * ct * np.cos(s["phi"])
        s["y"] = s["r"] * ct * np.sin(s["phi"])
        s["z"] = s["r"] * np.sin(s["theta"])

    # --- controller: phase, references --------------------------------------------------
    phase_ok = False
    if ctrl is not None and source:
        c = _at(base, ctrl.stamp_ns, ctrl.position)
        for i, name in enumerate(itf.CONTROLLER_NAMES):
            if name in s:
                s[name] = c[:, i]
        s["phase_code"] = c[:, 11]
        # the mode: mode_code; a bag of an earlier layout carried it in header.frame_id
        i_mode = itf.CONTROLLER_NAMES.index("mode_code")
        codes = ctrl.position[:, i_mode]
        named = [
            itf.mode_name(itf.CONTROLLER_MODES, c) if c == c else f
            for c, f in zip(codes.tolist(), ctrl.frame_id, strict=True)
        ]
        frame = dict(zip(ctrl.stamp_ns.tolist(), named, strict=True))
        s["mode"] = np.array([frame.get(k, "") for k in base.tolist()], dtype=object)
        phase_ok = True
    elif PHASE in have and source:
        changes = [(log, rawbag.decode(raw.topics[PHASE], d).data) for log, d in msgs[PHASE]]
        logs = np.array([c[0] for c in changes], dtype=np.int64)
        codes = np.array([PHASES.index(c[1]) if c[1] in PHASES else -1 for c in changes])
        held = _held(base, logs, codes.astype(float))
        held[np.isnan(held)] = codes[0]
        s["phase_code"] = held
        phase_ok = True
        notes.append(
            f"no {CONTROLLER_STATE}: phase from {PHASE} by log time, theta_ref "
            f"= control.theta_ref = {params.control.theta_ref:g} rad of the parameters"
        )
    elif source:
        why = f"no phase: needs {PHASE_NEEDS}"
        for prod in ("metrics", "path", "energy", "gamma"):
            unavailable[prod] = why
    if source and ctrl is None:
        s["theta_ref"] = np.full(n, params.control.theta_ref)
    codes = np.nan_to_num(s["phase_code"], nan=-1).astype(int)
    names = np.array([*PHASES, "unknown"], dtype=object)
    s["phase"] = names[np.where((codes >= 0) & (codes < len(PHASES)), codes, len(PHASES))]

    # --- estimator ----------------------------------------------------------------------
    if ESTIMATE in have and source:
        est = _read_layout(ESTIMATE, msgs.pop(ESTIMATE), itf.ESTIMATE_NAMES, notes)
        e = _at(base, est.stamp_ns, est.position[:, :7])
        for i, name in enumerate(
            ("phi_est", "theta_est", "r_est", "gamma", "gamma_r", "regularization_c", "phi_w_est")
        ):
            s[name] = e[:, i]
    elif source:
        unavailable["gamma"] = f"no {ESTIMATE} (gamma and gamma_r are the estimator's)"

    # --- wind ---------------------------------------------------------------------------
    if SIM_WIND in have and source:
        ws, wv = rawbag.read_vectors(msgs.pop(SIM_WIND), raw.topics[SIM_WIND])
        w = _held(base, ws, wv)  # every step, or held at sim.viewer_rate
        s["wind_x"], s["wind_y"], s["wind_z"] = w[:, 0], w[:, 1], w[:, 2]
        s["wind_speed"] = np.hypot(w[:, 0], w[:, 1])
        s["wind_radial"] = radial_wind(s["theta"], s["phi"], w[:, 0], w[:, 1], w[:, 2])
        # as bag_metrics always did: the last true direction at a common stamp, 0 before any
        s["phi_w"] = _ffill(np.arctan2(w[:, 1], w[:, 0]), 0.0)
        s["force_model_truth"] = laws.traction_force(
            params.estimator.traction_coefficient(), s["wind_radial"], s["reel_speed"]
        )
    gw: dict[str, np.ndarray] = {k: np.zeros(0) for k, *_ in GROUND_WIND_COLUMNS}
    if GU_WIND in have:
        gs, gv = rawbag.read_vectors(msgs.pop(GU_WIND), raw.topics[GU_WIND])
        idx = _unique_last(gs)
        gs, gv = gs[idx], gv[idx]
        gt = gs.astype(float) * 1e-9
        speed = np.hypot(gv[:, 0], gv[:, 1])
        gw = {
            "t": gt,
            "wind_x": gv[:, 0],
            "wind_y": gv[:, 1],
            "speed": speed,
            "direction": np.arctan2(gv[:, 1], gv[:, 0]),
            "speed_1min": moving_average(gt, speed, WIND_AVERAGE_S),
        }
        if source:
            h = _held(base, gs, gv)
            s["ground_wind_x"], s["ground_wind_y"] = h[:, 0], h[:, 1]
            s["ground_wind_radial"] = radial_wind(s["theta"], s["phi"], h[:, 0], h[:, 1])
            s["force_model"] = laws.traction_force(
                params.estimator.traction_coefficient(), s["ground_wind_radial"], s["reel_speed"]
            )
            s["power_model"] = s["force_model"] * s["reel_speed"]
    else:
        unavailable["ground_wind"] = f"no {GU_WIND} (the ground anemometer)"
        if source:
            unavailable["force_model"] = (
                f"no {GU_WIND}: the model eqn:CWTFmodel takes the anemometer's wind"
            )
    if SIM_WIND not in have and source:
        if ESTIMATE in have:
            s["phi_w"] = _ffill(s["phi_w_est"], 0.0)
            notes.append(f"no {SIM_WIND}: phi_w for the metrics is the estimator's")
        elif GU_WIND in have:
            s["phi_w"] = _ffill(np.arctan2(s["ground_wind_y"], s["ground_wind_x"]), 0.0)
            notes.append(f"no {SIM_WIND}: phi_w for the metrics is the anemometer's")
        else:
            s["phi_w"] = np.full(n, params.wind.direction)
            notes.append(f"no wind topic: phi_w = wind.direction = {params.wind.direction:g}")

    # --- metrics ------------------------------------------------------------------------
    cycles: list[CycleMetrics] = []
    if source and phase_ok:
        cycles = cycle_metrics(
            s["t"],
            s["phase"],
            s["theta"],
            s["phi"],
            s["r"],
            s["force"],
            s["power"],
            s["theta_ref"],
            s["phi_w"],
            reel_in_speed=s["reel_in_speed"],
            reel_speed=s["reel_speed"],
        )
        if not cycles:
            unavailable["energy"] = "no power cycle: no traction phase in the data"
    force_fit = fit_force_model(s, params.estimator.traction_coefficient()) if (
        source and phase_ok and GU_WIND in have) else {}  # fmt: skip
    if "gamma" not in unavailable and source and phase_ok:
        if not any(math.isfinite(c.retraction_start_time) for c in cycles):
            unavailable["gamma"] = "no traction-to-retraction transition in the data"
    if raw.truncated:
        notes.append(f"truncated bag: {raw.truncated}")
    return Run(
        path=path,
        source=source,
        series=s,
        ground_wind=gw,
        cycles=cycles,
        params=params,
        params_source=params_source,
        topics=raw.topics,
        counts=raw.counts,
        unavailable=unavailable,
        notes=notes,
        diagnostics=_sim_diagnostics(raw),
        truncated=raw.truncated,
        namespace=raw.namespace,
        force_fit=force_fit,
        read_time_s=time.perf_counter() - t_start,
    )
