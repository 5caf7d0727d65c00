"""The paper-reproduction job (kite_gu.apps.reproduce, sec:results).

The quick mode runs end to end into a temporary directory: every claim is present with measured
values and a boolean verdict, every file is written, and one tracking-error point of
fig:TrackErr_PwrCycles equals what an independent run and ``cycle_metrics`` give.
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

    # sweeps: both controllers at every quick point, errors in range for complete runs
    for name, xs in (
        ("tracking_vs_reel_speed.csv", reproduce.QUICK.reel_speeds),
        ("tracking_vs_wind_speed.csv", reproduce.QUICK.wind_speeds),
    ):
        rows = _read_csv(out / name)
        assert {(float(r["x"]), r["controller"]) for r in rows} == {
            (x, c) for x in xs for c in reproduce.CONTROLLERS
        }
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
