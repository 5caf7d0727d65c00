"""The paper-reproduction job (kite_gu.apps.reproduce, sec:results).

The quick mode runs end to end into a temporary directory: every claim is present with measured
values and a boolean verdict, every file is written, and one tracking-error point of
fig:TrackErr_PwrCycles equals what an independent run and ``cycle_metrics`` give. Each claim
function is checked on hand-made data with hand-computed values; the experiments' scenario
files load and fly.
"""

import csv
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from kite_gu.apps import reproduce
from kite_gu.core import control as ctl
from kite_gu.core import laws, metrics, runner
from kite_gu.core.params import SystemParams, replace_path


def test_loyd_fit_recovers_known_coefficients():
    """eqn:CWTFmodel fit on synthetic traction data made with C_L = 0.8, E_eq = 3.5."""
    p = SystemParams()
    rng = np.random.default_rng(1)
    n = 4000
    wind_radial = 4.5 + 0.5 * rng.standard_normal(n)
    r_dot = 1.2 + 0.3 * rng.standard_normal(n)
    u = wind_radial - r_dot
    ccal = laws.traction_coefficient(p.environment.air_density, p.wing.area, 0.8, 3.5)
    series = {
        "t": np.arange(n) * 0.01,
        "phase": np.full(n, float(runner.PHASE_CODE[ctl.TRACTION])),
        "wind_radial": wind_radial,
        "r_dot": r_dot,
        "force": ccal * u**2,
        "tangential_speed": 3.5 * u,
        "c_l": np.full(n, 0.8),
        "e_eq": np.full(n, 3.5),
    }
    fit = reproduce.loyd_fit(series, p)
    assert fit["ccal_fit_kg_per_m"] == pytest.approx(ccal, rel=1e-9)
    assert fit["e_eq_fit"] == pytest.approx(3.5, rel=1e-9)
    assert fit["c_l_fit"] == pytest.approx(0.8, rel=1e-9)
    assert fit["held_out_mean_model_over_measured"] == pytest.approx(1.0, rel=1e-9)
    assert fit["fit_samples"] + fit["held_out_samples"] == n
    assert all(c["holds"] for c in reproduce.loyd_claims(fit)[:3])


def test_bad_input_is_refused_with_the_field_named():
    claims = reproduce.bad_input_claims()
    assert {c["id"] for c in claims} == {i for i in reproduce.CLAIM_IDS if i.startswith("bad_")}
    for c in claims:
        assert c["holds"], c
        assert all(m["refused"] and m["message"] != "accepted" for m in c["measured"])


def test_jobs_must_be_positive(tmp_path):
    with pytest.raises(SystemExit) as exc:
        reproduce.main(["--out", str(tmp_path), "--jobs", "0"])
    assert exc.value.code == 2


def test_tasks_of_equal_parameters_are_flown_once():
    """The quick plan's one-cycle scenarios are its sweeps' points at the default wind (and
    c x 1 the velocity-angle one): flown once, the series kept where a task wants it; the full
    plan's c x 1 is its default-wind velocity-angle point. Each flight is a function of its
    parameters (a seeded run), so the results are those of flying each."""
    from kite_gu.apps.reproduce import runs
    from kite_gu.apps.reproduce.plan import FULL, QUICK, make_tasks

    tasks = make_tasks(QUICK)
    flown, same = runs.distinct_flights(tasks)
    by_key = {t.key: t for t in tasks}
    assert {k: sorted(t.key for t in ts) for k, ts in same.items()} == {
        ("scenario", "elevation"): [("wind", "elevation", 5.0)],
        ("scenario", "velocity_angle"): [("c_scale", 1.0), ("wind", "velocity_angle", 5.0)],
        ("scenario", "velocity_angle_paper"): [("wind", "velocity_angle_paper", 5.0)],
    }
    assert len(flown) == len(tasks) - 4 and len({t.key for t in flown}) == len(flown)
    assert all(by_key[k].keep_series for k in same if k[1] in reproduce.CONTROLLERS)
    # a task keeping the series that comes after its twin is the one flown
    late = [by_key[("wind", "elevation", 5.0)], by_key[("scenario", "elevation")]]
    flown, same = runs.distinct_flights(late)
    assert [t.key for t in flown] == [("scenario", "elevation")]
    assert [t.key for t in same[("scenario", "elevation")]] == [("wind", "elevation", 5.0)]
    res = runs._shared({"series": {}, "wall": 3.0, "cycles": []}, late[0], late[1])
    assert res == {"wall": 0.0, "cycles": []}
    _, same = runs.distinct_flights(make_tasks(FULL))
    assert {k: [t.key for t in ts] for k, ts in same.items()} == {
        ("wind", "velocity_angle", 5.0): [("c_scale", 1.0)]
    }


def _read_csv(path):
    with path.open() as fh:
        return list(csv.DictReader(fh))


@pytest.mark.slow
def test_quick_mode_end_to_end(tmp_path):
    out = tmp_path / "repro"
    proc = subprocess.run(
        [sys.executable, "-m", "kite_gu.apps.reproduce", "--out", str(out), "--quick"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "done, elapsed" in proc.stderr and "left" in proc.stderr  # progress
    assert "total wall time" in proc.stdout

    claims = json.loads((out / "claims.json").read_text())
    ids = [c["id"] for c in claims]
    assert sorted(ids) == sorted(reproduce.CLAIM_IDS)
    assert len(ids) == len(set(ids))
    for c in claims:
        assert isinstance(c["holds"], bool), c["id"]
        assert c["measured"] not in (None, {}, [], ""), c["id"]
        assert c["statement"] and c["criterion"] and c["paper_label"], c["id"]
        assert c["id"] in proc.stdout  # the summary table

    info = json.loads((out / "run_info.json").read_text())
    assert info["mode"] == "quick"
    for name in info["files"]:
        path = out / name
        assert path.stat().st_size > 0, name
        if name.endswith(".png"):
            assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    expected = {
        "certificate.json",
        "c_scale.csv",
        "experiment1_cycles.csv",
        "experiment2_cycles.csv",
        "experiment1_force_model.png",
        "experiment2_force_model.png",
        "scenario_elevation.csv",
        "scenario_velocity_angle.csv",
        "phi_theta_elevation.png",
        "phi_theta_velocity_angle.png",
        "tracking_vs_reel_speed.csv",
        "tracking_vs_reel_speed.png",
        "tracking_vs_wind_speed.csv",
        "tracking_vs_wind_speed.png",
        "loyd_force_model.csv",
        "loyd_force_model.png",
        "turbulence.csv",
        *(f"turbulence_seed_{s:02d}.csv" for s in reproduce.QUICK.seeds),
    }
    assert expected <= set(info["files"])

    # time series: every SERIES column, time increasing, one cycle flown to 'done'
    series = _read_csv(out / "scenario_elevation.csv")
    assert set(series[0]) == {s[0] for s in runner.SERIES} | {"phase_name"}
    t = np.array([float(r["t"]) for r in series])
    assert np.all(np.diff(t) > 0) and series[-1]["phase_name"] == ctl.DONE

    # sweeps: every variant at every quick point, errors in range for complete runs
    for name, xs in (
        ("tracking_vs_reel_speed.csv", reproduce.QUICK.reel_speeds),
        ("tracking_vs_wind_speed.csv", reproduce.QUICK.wind_speeds),
    ):
        rows = _read_csv(out / name)
        assert {(float(r["x"]), r["controller"]) for r in rows} == {
            (x, c) for x in xs for c in reproduce.VARIANTS
        }
        if name.startswith("tracking_vs_reel"):  # flown as set: reel_in_schedule fixed
            assert all(float(r["reel_in_speed_set"]) == float(r["x"]) for r in rows)
        for r in rows:
            assert r["feedforward"] in ("load", "none")
            if r["complete"] == "true":
                assert 0.0 <= float(r["error"]) < 0.5 * math.pi
            else:
                assert r["notes"]  # the reason is recorded

    # one point recomputed independently: elevation controller, reel-in 2.5 m/s at W0 = 5 m/s
    p = SystemParams()
    for path, value in (
        ("control.retraction.controller", "elevation"),
        ("control.supervisor.cycles", 1),
        ("control.reeling.retraction_speed", -2.5),
        ("control.reeling.reel_in_schedule", "fixed"),
    ):
        p = replace_path(p, path, value)
    res = runner.run(p, duration=600.0)
    s = res.series
    cyc = metrics.cycle_metrics(
        s["t"],
        res.phase_names(),
        s["theta"],
        s["phi"],
        s["r"],
        s["force"],
        s["power"],
        s["theta_ref"],
        s["phi_w"],
    )
    row = next(
        r
        for r in _read_csv(out / "tracking_vs_reel_speed.csv")
        if float(r["x"]) == 2.5 and r["controller"] == "elevation"
    )
    assert float(row["error"]) == pytest.approx(cyc[0].retraction_tracking_error, rel=1e-12)

    # the new claims: present, with their numbers
    by_id = {c["id"]: c for c in claims}
    cert = by_id["certificate.elevation"]["measured"]
    assert cert["box"]["speeds"] == "schedule" and "nonlinear_check" in cert
    assert "box_from_zero_speed" in cert
    assert by_id["lq.table_gains"]["holds"]  # 2-3 % off the table
    assert len(by_id["lq.table_gains"]["measured"]["model_points"]) == 3
    assert by_id["gamma_r.crosswind"]["measured"]["velocity_angle"]["crosswind_samples"] > 0
    rows = _read_csv(out / "c_scale.csv")
    assert [float(r["c_scale"]) for r in rows] == list(reproduce.QUICK.c_scales)
    for n in reproduce.EXPERIMENTS:
        m = by_id[f"experiment{n}.force_model_values"]["measured"]
        assert 0.3 < m["c_l_fit"] < 1.5 and 1.5 < m["e_eq_fit"] < 6.0
    assert json.loads((out / "certificate.json").read_text())["schedule"]["certified"] in (
        True,
        False,
    )


def test_reel_in_forces_hand_computed():
    """The reel-in measures beside the force-ratio claim, on a hand-made cycle."""
    t = np.arange(10.0)
    names = np.array(["traction"] * 4 + ["transition"] * 3 + ["retraction"] * 3)
    force = np.array([400.0] * 4 + [600.0, 300.0, 300.0] + [100.0] * 3)
    r_dot = np.array([1.0] * 4 + [0.0, -1.0, -1.0] + [-2.0] * 3)
    phi = np.array([0.0] * 7 + [1.5, 1.6, 1.7])
    series = {
        "t": t,
        "phase": np.array([runner.PHASE_CODE[n] for n in names], dtype=float),
        "force": force,
        "r_dot": r_dot,
        "phi": phi,
        "phi_w": np.zeros_like(t),
    }
    zeros = np.zeros_like(t)
    cyc = metrics.cycle_metrics(t, names, zeros, phi, 100 + zeros, force, zeros, 1.0, 0.0)
    m = reproduce.reel_in_forces(series, cyc)
    assert cyc[0].traction_mean_force == 400.0
    # time mean over transition and retraction: (600 + 2 * 300 + 3 * 100) / 6 = 250 N
    assert m["transition_and_retraction_ratio"] == [pytest.approx(250.0 / 400.0)]
    # per metre reeled in: (300 + 300 + 3 * 2 * 100) / (1 + 1 + 3 * 2) = 150 N
    assert m["reel_in_weighted_ratio"] == [pytest.approx(150.0 / 400.0)]
    assert m["transition_reel_in_m"] == [pytest.approx(2.0)]
    assert m["retraction_reel_in_m"] == [pytest.approx(6.0)]
    assert m["handover_azimuth_rad"] == [pytest.approx(1.5)]


# ------------------------------------------------------------------ the new claims, by hand


def _cycles(names, force, power=None, theta=None, phi=None):
    """CycleMetrics of a hand-made series (time 0, 1, 2, ... s)."""
    n = len(names)
    t = np.arange(float(n))
    z = np.zeros(n)
    return metrics.cycle_metrics(
        t,
        np.array(names),
        z if theta is None else theta,
        z if phi is None else phi,
        100 + z,
        np.asarray(force, dtype=float),
        z if power is None else np.asarray(power, dtype=float),
        1.0,
        0.0,
    )


def _codes(names):
    return np.array([runner.PHASE_CODE[n] for n in names], dtype=float)


def test_gamma_r_stats_hand_computed():
    """Crosswind: the samples with v_t > 2 W only; static: the retraction samples with
    v_t < 0.1 W, offsets from pi/2 (left side) and from beta, circular spreads."""
    names = ["traction"] * 4 + ["retraction"] * 4
    t = np.arange(8.0)
    w = np.full(8, 5.0)
    # traction: v_t 20, 20, 8 (not fast: 8 < 10), 20 m/s
    vt = np.array([20.0, 20.0, 8.0, 20.0, 0.1, 0.2, 0.3, 2.0])
    gamma = np.array([1.0, -1.0, 0.0, 3.1, 0.0, math.pi, 1.0, 1.6])
    gamma_r = np.array([1.08, -1.3, 2.0, -3.1, 1.6, 1.5, 1.7, 1.6])
    phi = np.array([0.0] * 4 + [0.5 * math.pi] * 4)
    series = {
        "t": t,
        "phase": _codes(names),
        "gamma": gamma,
        "gamma_r": gamma_r,
        "tangential_speed": vt,
        "wind_speed": w,
        "phi": phi,
        "phi_w": np.zeros(8),
        "theta": np.ones(8),
    }
    st = reproduce.gamma_r_stats(series, 1.0)
    # |wrap(gamma_r - gamma)| of samples 0, 1, 3: 0.08, 0.3, 2 pi - 6.2 = 0.0831853
    d = sorted([0.08, 0.3, 2 * math.pi - 6.2])
    assert st["crosswind_samples"] == 3 and st["traction_samples"] == 4
    assert st["crosswind_median_rad"] == pytest.approx(d[1])
    assert st["crosswind_p95_rad"] == pytest.approx(np.percentile(d, 95))
    # bound asin(5/20) = 0.2527: 0.08 and 0.083 within, 0.3 not
    assert st["crosswind_share_within_bound"] == pytest.approx(2 / 3)
    # static: v_t 0.1, 0.2, 0.3 < 0.5 m/s (2.0 is not); gamma_r 1.6, 1.5, 1.7
    assert st["static_samples"] == 3 and st["retraction_samples"] == 4
    offs = sorted(abs(x - 0.5 * math.pi) for x in (1.6, 1.5, 1.7))
    assert st["static_offset_median_rad"] == pytest.approx(offs[1])
    # beta at phi - phi_W = pi/2 is pi/2: the offset from beta is the offset from pi/2
    assert st["static_beta_offset_median_rad"] == pytest.approx(0.0, abs=1e-12)
    assert st["static_from_beta_median_rad"] == pytest.approx(offs[1])
    assert st["static_gamma_r_finite_share"] == 1.0

    def spread(a):
        r = math.hypot(np.mean(np.cos(a)), np.mean(np.sin(a)))
        return math.sqrt(-2 * math.log(r))

    assert st["static_gamma_r_spread_rad"] == pytest.approx(spread(np.array([1.6, 1.5, 1.7])))
    assert st["static_gamma_spread_rad"] == pytest.approx(spread(np.array([0.0, math.pi, 1.0])))
    claims = reproduce.gamma_r_claims({"a": st})
    assert [c["id"] for c in claims] == ["gamma_r.crosswind", "gamma_r.static"]
    # crosswind: median 0.083 <= 0.1 and p95 0.278 <= pi/6; static: median 0.0708 <= 0.3 and the
    # spread of gamma (about 1.6 rad) above that of gamma_r (0.08)
    assert claims[0]["holds"] and claims[1]["holds"]
    # the right side mirrors: gamma_r near -pi/2 there
    right = dict(series, gamma_r=-gamma_r, phi=-phi)
    st_r = reproduce.gamma_r_stats(right, math.nan)
    assert st_r["side"] == -1.0
    assert st_r["static_offset_median_rad"] == pytest.approx(offs[1])
    bad = dict(series, gamma_r=np.where(np.arange(8) == 5, np.nan, gamma_r))
    assert not reproduce.gamma_r_claims({"a": reproduce.gamma_r_stats(bad, 1.0)})[1]["holds"]


def test_circular_spread():
    assert reproduce.circular_spread(np.array([0.3, 0.3, np.nan])) == pytest.approx(0.0, abs=1e-6)
    # two angles pi/2 apart: R = cos(pi/4)
    want = math.sqrt(-2 * math.log(math.cos(math.pi / 4)))
    assert reproduce.circular_spread(np.array([0.0, 0.5 * math.pi])) == pytest.approx(want)
    assert math.isnan(reproduce.circular_spread(np.array([np.nan])))


def test_roll_stats_hand_computed():
    """psi = asin(delta / d_s) over the retraction samples only."""
    span = 2.0
    names = ["traction", "retraction", "retraction", "retraction", "retraction"]
    delta = np.array([1.9, 0.5, -0.6, 0.2, 0.0])  # the traction sample does not count
    t = np.arange(5.0)
    st = reproduce.roll_stats({"t": t, "phase": _codes(names), "delta": delta}, span)
    psis = [math.asin(x / span) for x in (0.5, 0.6, 0.2, 0.0)]
    assert st["samples"] == 4
    assert st["max_at_s"] == 2.0 and st["max_after_retraction_start_s"] == 1.0
    assert st["max_rad"] == pytest.approx(math.asin(0.3))
    assert st["p99_rad"] == pytest.approx(np.percentile(psis, 99))
    # 18 deg = 0.3142 rad: asin(0.3) = 0.3047 is within, so all are
    assert st["share_within"] == 1.0
    (c,) = reproduce.roll_claims({"elevation": st})
    assert c["id"] == "roll.elevation" and c["holds"]
    st2 = reproduce.roll_stats({"phase": _codes(names), "delta": delta * 1.1}, span)
    assert st2["max_rad"] == pytest.approx(math.asin(0.33))  # 19.3 deg
    assert not reproduce.roll_claims({"elevation": st2})[0]["holds"]


def test_lq_table_gains():
    """LQ with identity weights at r = 150 m, r_dot = -2.5 m/s, C = 0.15 (printed sign): the
    Riccati solution of the 2-state model, checked against robust.lq_design_at."""
    from scipy.linalg import solve_continuous_are

    lq = reproduce.lq_table_gains()
    a = np.array([[0.0, 1.0], [9.81 * math.sin(1.0) / 150.0, 5.0 / 150.0]])
    b = np.array([[0.0], [-0.15]])
    k = (b.T @ solve_continuous_are(a, b, np.eye(2), np.eye(1))).ravel()
    assert lq["k_lq"] == pytest.approx(list(k), rel=1e-9)
    assert lq["relative_difference"] == pytest.approx(
        [abs(k[0] + 1.4) / 1.4, abs(k[1] + 4.6) / 4.6]
    )
    pts = [
        {
            "r_m": 150.0,
            "reel_in_speed_m_s": 1.5,
            "c_theta": 0.08,
            "k_lq": [-1.9, -7.1],
            "k_flown": [-3.7, -18.6],
        }
    ]
    (c,) = reproduce.lq_claims(pts)
    assert c["holds"] == all(d <= 0.1 for d in lq["relative_difference"])
    assert c["measured"]["model_points"] == pts and "C = 0.0800" in c["note"]


def _cert(feasible: bool, margin: float) -> dict:
    """A certificate dict of the shape kite_gu.core.certificate.certify returns, by hand."""
    verts = [
        {"label": "corner A", "spectral_abscissa": -0.1, "decay_rate": 0.09},
        {"label": "corner B", "spectral_abscissa": -0.2, "decay_rate": 0.15},
    ]
    grid = {
        "wind_speeds": [3.0, 16.0],
        "lengths": [50.0, 150.0],
        "speeds": "schedule",
        "requested_speed_min": 1.5,
        "reel_in_speed_min": 0.0,
        "reel_in_speed_max": 3.5,
    }
    meas = {
        "grid": grid,
        "n_points": 10,
        "missing": [],
        "reel_in_speeds": [0.8, 3.5],
        "rho": {"min": 0.95, "max": 1.13, "min_at": {"wind_speed": 16.0}},
    }
    nl = {
        "n_unstable": 2,
        "n_points": 10,
        "unstable_at": [{"wind_speed": 3.0}, {"wind_speed": 6.0}],
        "max_spectral_abscissa": 1.5,
        "at": {"wind_speed": 6.0},
    }

    def loop(gains):
        return {
            "feasible": feasible,
            "margin": margin,
            "decay_rate": 0.09 if feasible else math.nan,
            "all_hurwitz": True,
            "spectral_abscissa": [-0.1, -0.2],
            "n_vertices": 2,
            "n_states": 4,
            "gains": gains,
            "bounds": {"r": [50.0, 150.0]},
            "limiting_reason": "bind the best common decay rate",
            "limiting": [0],
            "vertices": verts,
        }

    el = loop({"kappa": [0.3, 1.5], "k": None, "kappa_i": 0.0})
    el.update(rho_floor=0.55, nonlinear_check=nl)
    va = loop({"k_c": 0.6, "k_theta": -2.5})
    return {"measurement": meas, "elevation": el, "velocity_angle": va}


def test_certificate_claims_hand_made():
    claims = reproduce.certificate_claims(_cert(True, 0.09), _cert(False, -1e-11))
    assert [c["id"] for c in claims] == ["certificate.elevation", "certificate.velocity_angle"]
    el = claims[0]
    assert el["holds"] and el["measured"]["margin"] == 0.09
    assert el["measured"]["limiting"][0]["label"] == "corner A"
    assert el["measured"]["nonlinear_check"]["n_unstable"] == 2
    assert el["measured"]["nonlinear_check"]["unstable_wind_speeds_m_s"] == [3.0, 6.0]
    assert el["measured"]["box_from_zero_speed"]["feasible"] is False
    assert "unstable at 2 of 10" in el["note"] and "heading" in el["note"]
    assert not reproduce.certificate_claims(_cert(False, -1e-11))[1]["holds"]


def test_c_scale_claims_band():
    rows = [
        {"c_scale": k, "ended": "cycles", "end_phase": "done", "complete": True, "error": e}
        for k, e in ((0.5, 0.02), (1.0, 0.03), (2.0, 0.06))
    ]
    (c,) = reproduce.c_scale_claims(rows)
    assert c["measured"]["spread_rad"] == pytest.approx(0.04) and c["holds"]
    rows[2]["error"] = 0.08  # spread 0.06 > 0.05
    assert not reproduce.c_scale_claims(rows)[0]["holds"]
    rows[2].update(error=0.03, complete=False, ended="crash", end_phase="retraction")
    (c,) = reproduce.c_scale_claims(rows)
    assert not c["holds"] and "c x 2" in c["note"]


def _run(cycles, excursion, pitch=0.0):
    return {
        "cycles": cycles,
        "ended": "cycles",
        "end_phase": "done",
        "t_end": 10.0,
        "slack_samples": 0,
        "border_excursion": excursion,
        "base_pitch": pitch,
        "wind_speed": 5.0,
    }


def test_experiment_claims_hand_computed():
    """Force drop = mean traction / mean retraction force per cycle (1 / force_ratio), the net
    energy, the fitted values against the paper's, and the pitch effect."""
    names = ["traction"] * 4 + ["retraction"] * 4 + ["done"]
    force = [500.0] * 4 + [200.0] * 4 + [200.0]
    power = [1000.0] * 4 + [-300.0] * 4 + [0.0]
    cyc = _cycles(names, force, power)
    assert cyc[0].force_ratio == pytest.approx(0.4)
    fit = {
        "c_l_fit": 0.85,
        "e_eq_fit": 3.3,
        "c_l_sim_mean": 0.8,
        "e_eq_sim_mean": 3.5,
        "held_out_mean_model_over_measured": 1.0,
    }
    run = _run(cyc, [1.8], pitch=math.radians(1.0))
    claims = {c["id"]: c for c in reproduce.experiment_claims(2, run, fit, 1)}
    assert set(claims) == {
        f"experiment2.{k}"
        for k in ("cycles_complete", "force_drop", "net_energy_positive", "force_model_values")
    }
    fd = claims["experiment2.force_drop"]
    assert fd["measured"]["factor"] == [pytest.approx(2.5)] and fd["holds"]
    assert fd["measured"]["within_two_to_three"] == [True]
    # net (trapezoids over 1 s steps): 3 x 1000 + (1000 - 300) / 2 + 3 x (-300) - 300 / 2 J
    assert cyc[0].net_energy == pytest.approx(3000.0 + 350.0 - 900.0 - 150.0)
    assert claims["experiment2.net_energy_positive"]["holds"]
    assert claims["experiment2.cycles_complete"]["holds"]
    assert claims["experiment2.force_model_values"]["holds"]  # 0.85 vs 0.8, 3.3 vs 3.2
    # a drop by less than two fails; a fit far from the paper's fails
    cyc_low = _cycles(names, [500.0] * 4 + [300.0] * 5, power)
    fd_low = reproduce.experiment_claims(1, _run(cyc_low, [1.8]), fit, 1)[1]
    assert fd_low["measured"]["factor"] == [pytest.approx(500 / 300)] and not fd_low["holds"]
    far = dict(fit, e_eq_fit=2.0)
    assert not reproduce.experiment_claims(1, run, far, 1)[3]["holds"]  # 3.7 +- 20 %
    # the pitch effect: lower traction force, overshoot and E_eq with the increased pitch
    cyc_hi = _cycles(names, [600.0] * 4 + [200.0] * 5, power)
    default = {"run": _run(cyc_hi, [2.0], pitch=math.radians(-0.5)), "fit": dict(fit, e_eq_fit=3.7)}
    pe = reproduce.experiment_claims(2, run, fit, 1, default)[-1]
    assert pe["id"] == "experiment2.pitch_effect" and pe["holds"]
    assert pe["measured"]["traction_mean_force_N"] == [pytest.approx(500.0), pytest.approx(600.0)]
    default["run"]["border_excursion"] = [1.7]  # less overshoot with the default pitch
    assert not reproduce.experiment_claims(2, run, fit, 1, default)[-1]["holds"]


def _sweep_row(x, c, err, complete=True, flown=1.0):
    return {
        "x": x,
        "controller": c,
        "error": err,
        "complete": complete,
        "end": "" if complete else "crash",
        "feedforward_refused": False,
        "wind_speed": 5.0,
        "reel_in_speed": x,
        "reel_in_speed_flown": flown,
        "max_reel_in_speed": 1.95,
    }


def test_sweep_claims_judge_against_the_papers_law():
    rows = [
        _sweep_row(1.0, "elevation", 0.02),
        _sweep_row(1.0, reproduce.PAPER_LAW, 0.30),
        _sweep_row(1.0, "velocity_angle", 0.01),
        _sweep_row(2.5, "elevation", 0.05),
        _sweep_row(2.5, reproduce.PAPER_LAW, 0.04),
        _sweep_row(2.5, "velocity_angle", 0.06),
    ]
    every, feasible = reproduce.sweep_claims(rows, "reel")
    assert every["id"] == "tracking.reel_speed" and feasible["id"] == "tracking.reel_speed.feasible"
    assert every["measured"]["passed"] == 1 and not every["holds"]
    assert every["measured"]["elevation_below_flown_velocity_angle"] == 1  # at 2.5 only
    assert feasible["measured"]["total"] == 1 and feasible["holds"]  # 1.0 <= 1.95 m/s
    pt = feasible["measured"]["points"][0]
    assert pt["velocity_angle_flown_error"] == 0.01 and pt["velocity_angle_paper_error"] == 0.30
    assert "beyond this wing's maximum" in every["note"]


def test_no_control_parameter_follows_the_wind():
    """No oracle: tasks that differ in the simulated wind only set the same control.* and
    estimator.* parameters; no wind option maps to a ground-unit parameter."""
    tasks = reproduce.make_tasks(reproduce.FULL)
    ground = ("control.", "estimator.")

    def unit(task):
        return tuple((k, v) for k, v in task.overrides if k.startswith(ground))

    by_variant = {}
    for t in tasks:
        if t.key[0] == "wind":
            by_variant.setdefault(t.key[1], set()).add(unit(t))
            assert any(k == "wind.speed" and v == t.key[2] for k, v in t.overrides)
    assert set(by_variant) == set(reproduce.VARIANTS)
    assert all(len(v) == 1 for v in by_variant.values())
    for t in tasks:
        for k, _ in t.overrides:
            if k.startswith(ground):
                assert k in {
                    "control.retraction.controller",
                    "control.supervisor.cycles",
                    "control.reeling.retraction_speed",
                    "control.reeling.reel_in_schedule",
                    "control.retraction.velocity_angle_reference",
                    "control.retraction.velocity_angle_feedforward",
                    "control.retraction.gain",
                    "estimator.c_scale",
                }, (t.key, k)
    # the experiments' files set the simulated world, the controller and the wing only
    import yaml

    for n in reproduce.EXPERIMENTS:
        data = yaml.safe_load(reproduce.experiment_file(n).read_text())
        assert set(data) <= {"wind", "sim", "control", "wing"}
        assert set(data["control"]) == {"retraction"}
        assert set(data["control"]["retraction"]) == {"controller"}


def test_experiment_files_define_the_papers_conditions():
    from kite_gu.core.params import load_params

    p1 = load_params(reproduce.experiment_file(1))
    p2 = load_params(reproduce.experiment_file(2))
    d = SystemParams()
    assert (p1.wind.speed, p1.wind.direction) == (4.6, -0.4)
    assert (p2.wind.speed, p2.wind.direction) == (5.0, 0.5)
    for p in (p1, p2):
        assert p.wind.shear_exponent == 0.14 and p.wind.turbulence_intensity == 0.1
        assert p.wind.reference_height == 5.0 and p.sim.initial.phi == p.wind.direction
        assert p.estimator == d.estimator  # the ground unit is not told the conditions
    assert p1.control.retraction.controller == "velocity_angle" and p1.wing == d.wing
    assert p2.control.retraction.controller == "elevation"
    assert p2.wing.base_pitch == pytest.approx(math.radians(1.0))
    assert p2.wing.base_pitch > d.wing.base_pitch  # "slightly increased"


@pytest.mark.slow
@pytest.mark.parametrize("n", [1, 2])
def test_experiment_files_fly(n):
    """Each experiment's file flies one power cycle through the same option mapping as
    scripts/run.sh (--params FILE --cycles 1)."""
    from kite_gu import scenario

    sc = scenario.build(str(reproduce.experiment_file(n)), cycles=1)
    res = runner.run(sc.params, duration=reproduce.run_duration(sc.params))
    assert res.ended == "cycles", res.ended
    assert len(res.cycles) == 1 and res.cycles[0].complete
    assert res.cycles[0].net_energy > 0.0
