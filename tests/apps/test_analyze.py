"""The bag analysis (kite_gu.analysis, ``analyze``), on the committed reference bag.

Every check compares what the analysis read, computed or drew with an independent reading of
the same bag (rosbags decoding every message, :func:`kite_gu.bag.read_bag`) and with the
project's own formulas (``cycle_metrics``, ``laws.traction_force``): the figures' data are taken
back out of the matplotlib Figure objects. Bad input (not a bag, missing topics, a truncated
file) is made from copies of the reference bag.
"""

from __future__ import annotations

import csv
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import bagcopy
import numpy as np
import pytest
from mainrun import run_main

from kite_gu import bag as kbag
from kite_gu.analysis import figures, rawbag, report
from kite_gu.analysis.series import GROUND_WIND_COLUMNS, SERIES_COLUMNS, load_run
from kite_gu.apps import analyze, bag_metrics
from kite_gu.core import laws
from kite_gu.core.control import PHASES
from kite_gu.core.metrics import cycle_metrics
from kite_gu.core.params import load_params
from kite_gu.ros import interface as itf

REPO = Path(__file__).resolve().parents[2]
REF = REPO / "bags" / "reference"
REF_BAG = REF / "bag"
#: CycleMetrics fields newer than the reference run's metrics.json
NEW_CYCLE_FIELDS = {
    "force_ratio",
    "retraction_cost",
    "retraction_cost_share",
    "reel_in_speed_set",
    "reel_in_speed_mean",
}

pytestmark = pytest.mark.skipif(
    not (REF_BAG / "metadata.yaml").is_file(),
    reason=f"the reference bag {REF_BAG} is not there (committed with the reference run)",
)


# ------------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def run():
    return load_run(REF_BAG)


def _stamp(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


@pytest.fixture(scope="module")
def decoded():
    """The reference bag decoded message by message with rosbags (not the analysis' reader):
    ``topic -> {stamp_ns: msg}``."""
    topics = [itf.SIM_STATE, itf.CONTROLLER_STATE, itf.ESTIMATE, itf.WIND, itf.SIM_WIND]
    msgs = kbag.read_bag(REF_BAG, topics)
    return {t: {_stamp(m): m for _, m in msgs[t]} for t in topics}


@pytest.fixture(scope="module")
def params():
    return load_params(REF / "params.yaml")


def _run_cli(*args: str, process: bool = False) -> subprocess.CompletedProcess:
    """``analyze ARGS``: in this process (``kite_gu.apps.analyze.main``, its output captured),
    or with ``process`` as ``python -m kite_gu.apps.analyze`` (the entry point, once)."""
    if process:
        return subprocess.run(
            [sys.executable, "-m", "kite_gu.apps.analyze", *args],
            capture_output=True,
            text=True,
            timeout=300,
        )
    return run_main(analyze.main, args)


def _copy_without(dst: Path, drop: set[str]) -> Path:
    """A copy of the reference bag without the topics ``drop`` (raw messages, uncompressed)."""
    return bagcopy.copy_bag(REF_BAG, dst, drop=drop)


def _lines(fig, prefix: str) -> dict:
    return {
        ln.get_gid(): ln
        for ax in fig.axes
        for ln in ax.get_lines()
        if ln.get_gid() and ln.get_gid().startswith(prefix)
    }


# ------------------------------------------------------------------------ reading the bag
def test_series_equal_the_decoded_messages(run, decoded):
    s = run.series
    st, ctrl, est = decoded[itf.SIM_STATE], decoded[itf.CONTROLLER_STATE], decoded[itf.ESTIMATE]
    stamps = sorted(set(st) & set(ctrl))
    assert run.source == "truth"
    assert np.array_equal(s["t"], np.array(stamps) * 1e-9)
    get = {
        "theta": lambda k: st[k].position[0],
        "phi": lambda k: st[k].position[1],
        "r": lambda k: st[k].position[2],
        "force": lambda k: st[k].position[5],
        "power": lambda k: st[k].position[7],
        "reel_speed": lambda k: st[k].velocity[3],
        "theta_ref": lambda k: ctrl[k].position[3],
        "gamma_ref": lambda k: ctrl[k].position[1],
        "phase_code": lambda k: ctrl[k].position[11],
        "gamma": lambda k: est[k].position[3],
        "gamma_r": lambda k: est[k].position[4],
    }
    for name, f in get.items():
        expect = np.array([f(k) for k in stamps], dtype=float)
        assert np.array_equal(s[name], expect, equal_nan=True), name
    assert list(s["mode"]) == [ctrl[k].header.frame_id for k in stamps]
    assert list(s["phase"]) == [PHASES[int(ctrl[k].position[11])] for k in stamps]
    w = decoded[itf.SIM_WIND]
    assert np.array_equal(s["wind_x"], [w[k].vector.x if k in w else np.nan for k in stamps],
                          equal_nan=True)  # fmt: skip


def test_scan_reads_the_same_bytes_as_rosbags():
    from rosbags.highlevel import AnyReader

    raw = rawbag.scan_mcap(kbag.find_mcap(REF_BAG), {itf.SIM_STATE, itf.WIND})
    assert raw.truncated == ""
    with AnyReader([REF_BAG], default_typestore=kbag.jazzy_typestore()) as reader:
        conns = [c for c in reader.connections if c.topic in (itf.SIM_STATE, itf.WIND)]
        want: dict[str, list] = {itf.SIM_STATE: [], itf.WIND: []}
        for c, t, data in reader.messages(connections=conns):
            want[c.topic].append((t, bytes(data)))
        counts = {c.topic: c.msgcount for c in reader.connections}
    for topic, msgs in want.items():
        assert sorted(raw.messages[topic]) == sorted(msgs), topic
    assert {t: raw.counts[t] for t in counts} == counts


def test_metrics_are_cycle_metrics_of_the_bag(run, decoded):
    """The one definition: the reference run's metrics.json (bag_metrics at recording time),
    cycle_metrics of the decoded messages, and the analysis agree."""
    committed = json.loads((REF / "metrics.json").read_text())["cycles"]
    ours = [c.as_dict() for c in run.cycles]
    assert len(ours) == len(committed) >= 1
    for a, b in zip(ours, committed, strict=True):
        # the fields added since the recording are computed from the bag too
        assert set(b) <= set(a) and set(a) - set(b) <= NEW_CYCLE_FIELDS, set(a) ^ set(b)
        for k in b:
            if isinstance(b[k], float):
                assert a[k] == pytest.approx(b[k], rel=1e-12, abs=1e-12), k
            else:
                assert a[k] == b[k], k
    assert ours[0]["complete"] and ours[0]["retraction_duration"] > 0
    # cycle_metrics of the decoded messages, joined here
    st, ctrl, w = decoded[itf.SIM_STATE], decoded[itf.CONTROLLER_STATE], decoded[itf.SIM_WIND]
    ks = sorted(set(st) & set(ctrl))
    phi_w, last = [], 0.0
    for k in ks:
        last = math.atan2(w[k].vector.y, w[k].vector.x) if k in w else last
        phi_w.append(last)
    again = cycle_metrics(
        np.array(ks) * 1e-9,
        np.array([PHASES[int(ctrl[k].position[11])] for k in ks]),
        *(np.array([st[k].position[i] for k in ks]) for i in (0, 1, 2, 5, 7)),
        np.array([ctrl[k].position[3] for k in ks]),
        np.array(phi_w),
        # the scheduled reel-in speed (position 13; NaN in a bag of the earlier layout) and
        # the drum's reel-out speed (velocity of line_released)
        reel_in_speed=np.array(
            [ctrl[k].position[13] if len(ctrl[k].position) > 13 else np.nan for k in ks]
        ),
        reel_speed=np.array([st[k].velocity[3] for k in ks]),
    )
    # NaN-aware: the same JSON text
    assert json.dumps([c.as_dict() for c in again]) == json.dumps(ours)
    old = bag_metrics.read_run(REF_BAG)
    for k in ("t", "theta", "phi", "r", "force", "power", "theta_ref", "phi_w"):
        assert np.array_equal(old[k], run.series[k]), k
    for k in ("reel_in_speed", "reel_speed"):
        assert np.array_equal(old[k], run.series[k], equal_nan=True), k


# -------------------------------------------------------------------------------- figures
def test_path_figure_spans_both_phases(run, decoded):
    fig = figures.path(run)
    lines = _lines(fig, "path:")
    assert {"path:traction", "path:transition", "path:retraction"} <= set(lines)
    st, ctrl = decoded[itf.SIM_STATE], decoded[itf.CONTROLLER_STATE]
    c = run.cycles[0]
    for name in ("traction", "retraction"):
        stamps = [
            k
            for k in sorted(set(st) & set(ctrl))
            if PHASES[int(ctrl[k].position[11])] == name and c.start <= k * 1e-9 <= c.end
        ]
        expect = {(st[k].position[1], st[k].position[0]) for k in stamps}
        x, y = lines[f"path:{name}"].get_data()
        ok = np.isfinite(x)
        drawn = set(zip(x[ok].tolist(), y[ok].tolist(), strict=True))
        assert expect <= drawn, name  # every sample of the phase is on its line
        assert len(drawn - expect) <= 2  # plus the first sample after each run
    # the two phases are far apart on the sphere: retraction high, traction low
    ty = lines["path:traction"].get_ydata()
    ry = lines["path:retraction"].get_ydata()
    assert np.nanmean(ry) > np.nanmean(ty) + 0.3


def test_force_model_line_is_the_formula_at_the_recorded_points(run, decoded, params):
    """fig:Exp_PwrCycle_wCWTF: the model line is eqn:CWTFmodel of the anemometer's wind along
    the line and the drum speed at every recorded stamp."""
    fig = figures.force_model(run)
    lines = _lines(fig, "")
    st, ctrl, wind = decoded[itf.SIM_STATE], decoded[itf.CONTROLLER_STATE], decoded[itf.WIND]
    stamps = sorted(set(st) & set(ctrl))
    wind_stamps = sorted(wind)
    ccal = laws.traction_coefficient(
        params.estimator.air_density,
        params.estimator.wing_area,
        params.estimator.lift_coefficient,
        params.estimator.efficiency,
    )
    expect = []
    j = -1
    for k in stamps:
        while j + 1 < len(wind_stamps) and wind_stamps[j + 1] <= k:
            j += 1
        if j < 0:
            expect.append(math.nan)
            continue
        w = wind[wind_stamps[j]].vector
        th, ph, l_dot = st[k].position[0], st[k].position[1], st[k].velocity[3]
        w_r = (w.x * math.cos(ph) + w.y * math.sin(ph)) * math.cos(th)
        expect.append(laws.traction_force(ccal, w_r, l_dot))
    expect = np.array(expect)
    model = lines["force:model"]
    assert np.array_equal(model.get_xdata(), np.array(stamps) * 1e-9)
    assert np.allclose(model.get_ydata(), expect, rtol=1e-12, atol=0.0, equal_nan=True)
    assert np.isfinite(expect).sum() > 0.9 * len(stamps)
    measured = lines["force:measured"].get_ydata()
    assert np.array_equal(measured, [st[k].position[5] for k in stamps])
    power = lines["power:model"].get_ydata() * 1e3
    l_dot = np.array([st[k].velocity[3] for k in stamps])
    assert np.allclose(power, expect * l_dot, rtol=1e-9, equal_nan=True)
    # the fitted model is the same formula with the fitted coefficient
    fit = run.force_fit["ccal_fit_kg_per_m"]
    assert np.allclose(lines["force:model_fit"].get_ydata(), expect * fit / ccal, rtol=1e-9,
                       equal_nan=True)  # fmt: skip


def test_energy_bars_are_the_metrics(run):
    fig = figures.energy(run)
    ax = fig.axes[0]
    bars = {c.get_label(): [p.get_height() for p in c.patches] for c in ax.containers}
    assert set(bars) == {"traction_energy", "retraction_energy", "net_energy"}
    for key, heights in bars.items():
        assert np.allclose(np.array(heights) * 1e3, [getattr(c, key) for c in run.cycles],
                           rtol=1e-12)  # fmt: skip


def test_gamma_figure_shows_the_transition(run, decoded):
    fig = figures.gamma(run)
    c = run.cycles[0]
    lines = _lines(fig, "gamma:")
    assert lines["gamma:traction_end"].get_xdata()[0] == c.traction_end_time
    assert lines["gamma:retraction_start"].get_xdata()[0] == c.retraction_start_time
    est = decoded[itf.ESTIMATE]
    for gid, i in (("gamma:gamma", 3), ("gamma:gamma_r", 4)):
        x, y = lines[gid].get_data()
        ok = np.isfinite(y)
        assert x[ok].min() < c.traction_end_time < c.retraction_start_time < x[ok].max()
        got = dict(zip(np.round(x[ok] * 1e9).astype(np.int64).tolist(), y[ok].tolist(),
                       strict=True))  # fmt: skip
        assert got and all(est[k].position[i] == v for k, v in got.items()), gid
        # NaN only where the angle wraps (a jump of more than pi)
        assert (~ok).sum() == (np.abs(np.diff(y[ok])) > math.pi).sum()


def test_angles_and_length_figures(run):
    a = _lines(figures.angles(run), "angles:")
    s = run.series
    assert np.array_equal(a["angles:theta_ref"].get_ydata(), s["theta_ref"])
    assert np.array_equal(a["angles:theta"].get_ydata(), s["theta"])
    ln = _lines(figures.length(run), "length:")
    assert np.array_equal(ln["length:r"].get_ydata(), s["r"])
    sup = run.params.control.supervisor
    assert ln["length:max"].get_ydata()[0] == sup.max_length
    assert s["r"].max() >= sup.max_length - 1.0  # the reference cycle reached it


def test_ground_wind_average_is_the_trailing_minute(run, decoded):
    lines = _lines(figures.ground_wind(run), "wind:")
    w = decoded[itf.WIND]
    ks = sorted(w)
    t = np.array(ks) * 1e-9
    speed = np.array([math.hypot(w[k].vector.x, w[k].vector.y) for k in ks])
    avg = lines["wind:average"].get_ydata()
    assert np.array_equal(lines["wind:speed"].get_ydata(), speed)
    for i in (0, len(ks) // 3, len(ks) - 1):
        sel = (t > t[i] - 60.0) & (t <= t[i])
        assert avg[i] == pytest.approx(speed[sel].mean(), rel=1e-12)


def test_path3d_and_its_ground_projection(run):
    lines = _lines(figures.path3d(run), "path3d:")
    s = run.series
    x, y, z = lines["path3d:ground"].get_data_3d()
    assert np.all(z == 0.0)
    ct = np.cos(s["theta"])
    assert np.allclose(x, s["r"] * ct * np.cos(s["phi"]), rtol=1e-12)
    assert np.allclose(y, s["r"] * ct * np.sin(s["phi"]), rtol=1e-12)
    _, _, zt = lines["path3d:traction"].get_data_3d()
    ok = np.isfinite(zt)
    assert np.allclose(zt[ok], (s["r"] * np.sin(s["theta"]))[ok], rtol=1e-12)


# ------------------------------------------------------------------------------ CSV export
def _documented_columns(section: str) -> dict[str, str]:
    """``name -> unit`` of the table under the heading ``section`` of docs/analysis.md."""
    text = (REPO / "docs" / "analysis.md").read_text()
    part = text.split(section, 1)[1].split("\n#", 1)[0]
    rows = re.findall(r"^\| `([a-z_0-9]+)` \| ([^|]+) \|", part, flags=re.M)
    return {name: unit.strip() for name, unit in rows}


def test_csv_round_trip_with_documented_columns(run, tmp_path):
    files = report.write_series(tmp_path, run)
    assert files == ["series.csv", "ground_wind.csv"]
    for name, spec, data, section in (
        ("series.csv", SERIES_COLUMNS, run.series, "### series.csv"),
        ("ground_wind.csv", GROUND_WIND_COLUMNS, run.ground_wind, "### ground_wind.csv"),
    ):
        with (tmp_path / name).open() as fh:
            rows = list(csv.DictReader(fh))
        cols = [c[0] for c in spec]
        assert list(rows[0]) == cols
        assert len(rows) == data["t"].size
        doc = _documented_columns(section)
        assert set(doc) == set(cols), name
        assert all(doc[c[0]] == c[1] for c in spec), name
        for col in cols:
            got = [r[col] for r in rows]
            if col in ("phase", "mode"):
                assert got == [str(v) for v in data[col]], col
            else:
                v = np.array([float(g) for g in got])
                assert np.allclose(v, data[col], rtol=1e-9, atol=0.0, equal_nan=True), col


# ------------------------------------------------------------------------ command line
def test_cli_writes_report_figures_and_metrics(run, tmp_path):
    out = tmp_path / "an"
    proc = _run_cli(str(REF_BAG), "--out", str(out), process=True)
    assert proc.returncode == 0, proc.stderr
    assert "cycle" in proc.stdout and "E_out kJ" in proc.stdout
    text = (out / "report.md").read_text()
    for _, name, _ in figures.FIGURES.values():
        assert f"]({name})" in text, name
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    m = json.loads((out / "metrics.json").read_text())
    assert m["cycles"][0]["net_energy"] == pytest.approx(run.cycles[0].net_energy, rel=1e-12)
    assert m["unavailable"] == {} and m["truncated"] == ""


def test_compare_two_bags(run, tmp_path):
    other = _copy_without(tmp_path / "no_estimator", {itf.ESTIMATE, itf.ESTIMATED_WIND})
    out = tmp_path / "cmp"
    proc = _run_cli(str(REF_BAG), str(other), "--compare", "--out", str(out))
    assert proc.returncode == 1, proc.stderr  # the second has no gamma figure
    text = (out / "compare.md").read_text()
    assert "reference" in text and "no_estimator" in text
    assert "(gamma: no /estimator/estimate" in text
    runs = [run, load_run(other)]
    fig = figures.compare_energy(runs)
    for key in ("traction_energy", "net_energy"):
        for j, r in enumerate(runs):
            heights = [
                p.get_height()
                for ax in fig.axes
                for c in ax.containers
                for p in c.patches
                if p.get_gid() == f"compare:{key}:{j}"
            ]
            assert np.allclose(np.array(heights) * 1e3, [getattr(c, key) for c in r.cycles])
    assert (out / "compare_energy.png").is_file() and (out / "reference" / "path.png").is_file()


# -------------------------------------------------------------------------------- bad input
def test_not_a_bag(tmp_path):
    f = tmp_path / "notes.txt"
    f.write_text("not a bag\n")
    for path, words in (
        (f, "is not a bag"),
        (tmp_path, "is not a bag"),
        (tmp_path / "nothing", "does not exist"),
    ):
        proc = _run_cli(str(path))
        assert proc.returncode == 2, (path, proc.stderr)
        assert words in proc.stderr and str(path) in proc.stderr


def test_bag_without_estimator_topics(run, tmp_path):
    bag = _copy_without(tmp_path / "bag", {itf.ESTIMATE, itf.ESTIMATED_WIND})
    r = load_run(bag, REF / "params.yaml")
    assert set(r.unavailable) == {"gamma"}
    assert itf.ESTIMATE in r.unavailable["gamma"]
    assert [c.as_dict() for c in r.cycles] == [c.as_dict() for c in run.cycles]
    out = tmp_path / "an"
    proc = _run_cli(str(bag), "--out", str(out), "--params", str(REF / "params.yaml"))
    assert proc.returncode == 1
    assert "no gamma" in proc.stderr and itf.ESTIMATE in proc.stderr
    assert (out / "path.png").is_file() and (out / "energy.png").is_file()
    assert not (out / "gamma.png").exists()
    assert itf.ESTIMATE in (out / "report.md").read_text()


def test_bag_without_truth_uses_the_sensors(run, tmp_path):
    bag = _copy_without(tmp_path / "bag", {itf.SIM_STATE, itf.SIM_WIND, itf.SIM_ODOM})
    r = load_run(bag, REF / "params.yaml")
    assert r.source == "sensors" and r.unavailable == {}
    s = r.series
    assert s["t"].size > 0.99 * run.series["t"].size
    # line angles and drum length are noisy measurements of the truth
    k = np.searchsorted(run.series["t"], s["t"])
    assert np.nanmax(np.abs(s["theta"] - run.series["theta"][k])) < 0.05
    assert np.nanmax(np.abs(s["r"] - run.series["r"][k])) < 1.0
    assert len(r.cycles) == len(run.cycles)
    assert r.cycles[0].traction_duration == pytest.approx(run.cycles[0].traction_duration,
                                                          abs=0.02)  # fmt: skip


def test_bag_without_controller_state_takes_the_latched_phase(run, tmp_path):
    bag = _copy_without(tmp_path / "bag", {itf.CONTROLLER_STATE})
    r = load_run(bag, REF / "params.yaml")
    assert r.unavailable == {}
    assert any(itf.PHASE in n for n in r.notes)
    assert np.all(r.series["theta_ref"] == r.params.control.theta_ref)
    # the phase changes by log time: within a control period of the stamped ones
    assert len(r.cycles) == len(run.cycles)
    for a, b in zip(r.cycles, run.cycles, strict=True):
        assert a.traction_end_time == pytest.approx(b.traction_end_time, abs=0.021)
        assert a.retraction_start_time == pytest.approx(b.retraction_start_time, abs=0.021)
        assert a.net_energy == pytest.approx(b.net_energy, rel=0.02)


def test_bag_without_any_state(tmp_path):
    keep = {itf.WIND, itf.CLOCK}
    with kbag.open_bag(REF_BAG) as reader:
        drop = {c.topic for c in reader.connections} - keep
    bag = _copy_without(tmp_path / "bag", drop)
    out = tmp_path / "an"
    proc = _run_cli(str(bag), "--out", str(out))
    assert proc.returncode == 1
    assert "no metrics" in proc.stderr and itf.SIM_STATE in proc.stderr
    assert (out / "ground_wind.png").is_file() and not (out / "path.png").exists()


def test_truncated_bag_is_analysed_as_far_as_it_goes(run, tmp_path):
    cut = tmp_path / "cut"
    cut.mkdir()
    data = kbag.find_mcap(REF_BAG).read_bytes()
    (cut / "cut.mcap").write_bytes(data[: int(len(data) * 0.6)])
    (cut / "metadata.yaml").write_bytes((REF_BAG / "metadata.yaml").read_bytes())
    r = load_run(cut)
    assert "truncated" in r.truncated and "complete chunks" in r.truncated
    n = r.series["t"].size
    assert 0.3 * run.series["t"].size < n < 0.8 * run.series["t"].size
    for k in ("t", "theta", "force", "power", "gamma_r"):
        assert np.array_equal(r.series[k], run.series[k][:n], equal_nan=True), k
    proc = _run_cli(str(cut), "--out", str(tmp_path / "an"))
    assert proc.returncode == 1
    assert "truncated" in proc.stderr and "kite_gu.bag recover" in proc.stderr
    assert (tmp_path / "an" / "path.png").is_file()
    with pytest.raises(kbag.BagError, match="truncated"):
        bag_metrics.read_run(cut)


def test_default_output_directory(tmp_path):
    (tmp_path / "run" / "bag").mkdir(parents=True)
    assert analyze.default_out(tmp_path / "run" / "bag") == tmp_path / "run" / "analysis"
    (tmp_path / "x.mcap").write_bytes(b"")
    assert analyze.default_out(tmp_path / "x.mcap") == tmp_path / "x_analysis"


# --------------------------------------------------------------------- paper reproduction
def test_progress_bar_estimates_the_time_left_from_the_cost_done(monkeypatch):
    import io

    from kite_gu.analysis import progress

    now = [100.0]
    monkeypatch.setattr(progress.time, "perf_counter", lambda: now[0])
    out = io.StringIO()
    bar = progress.Progress(total=400.0, count=4, prefix="[x] ", stream=out, live=False)
    now[0] = 130.0
    bar.advance(100.0, "first")  # a quarter of the cost in 30 s: 90 s left
    now[0] = 160.0
    bar.advance(300.0, "rest")
    lines = out.getvalue().splitlines()
    assert lines[0] == "[x] [#####...............] 1/4 done, elapsed 30 s, ~90 s left  (first)"
    assert lines[1] == "[x] [####################] 2/4 done, elapsed 60 s, ~0 s left  (rest)"
    live = io.StringIO()
    bar = progress.Progress(total=10.0, count=1, stream=live, live=True)
    bar.set(5.0)
    bar.close()
    assert live.getvalue().startswith("\r[##########..........] 0/1 done")
    assert live.getvalue().endswith("\n") and live.getvalue().count("\n") == 1


def test_claims_report_lists_every_claim_and_the_failing_ones_with_reasons(tmp_path):
    from kite_gu.analysis.claims_report import write_claims_report
    from kite_gu.apps import reproduce

    claims = [
        reproduce.claim(
            "a.ok", "sec:results", "x | y holds", 1.0, "x < 2", {"x": 1.0}, True, "x 1"
        ),
        reproduce.claim(
            "b.bad",
            "fig:F",
            "z is small",
            0.1,
            "z < 0.2",
            {"z": 0.5},
            False,
            "z 0.5",
            "the wing is heavier",
        ),  # fmt: skip
    ]
    meta = {"mode": "quick", "runs": 2, "jobs": 1, "wall_time_s": 3.0}
    text = write_claims_report(tmp_path, claims, ["f.png", "f.csv"], meta).read_text()
    assert "**1 of 2 claims hold**" in text
    bad = text.split("## Claims that do not hold", 1)[1].split("\n## ", 1)[0]
    assert "`b.bad`" in bad and "the wing is heavier" in bad and "a.ok" not in bad
    rows = [ln for ln in text.splitlines() if ln.startswith("| `")]
    assert len(rows) == 2 and rows[0].count(" | ") == 6  # the | of the statement is escaped
    assert rows[1].endswith("| **no** |") and rows[0].endswith("| yes |")
    assert "![f.png](f.png)" in text and "(f.csv)" in text


def test_graph_claims_are_the_scenario_claims_of_the_bag(run):
    from kite_gu.apps import reproduce

    g = reproduce.graph_result(run)
    done = np.flatnonzero(run.series["phase"] == "done")
    assert g["series"]["t"][-1] == run.series["t"][done[0]]
    claims = {c["id"]: c for c in reproduce.graph_claims({c: g for c in reproduce.CONTROLLERS})}
    assert all(i.startswith("graph.") for i in claims)
    tracking = claims["graph.elevation.theta_tracking"]
    assert tracking["measured"]["mean_abs_error_rad"] == [g["cycles"][0].retraction_tracking_error]
    assert tracking["holds"] == (g["cycles"][0].retraction_tracking_error < 0.2)
    # cut at the first 'done' sample: the cycle ends there, energies as far as that sample
    c = g["cycles"][0]
    assert c.end == run.series["t"][done[0]]
    assert c.traction_energy == run.cycles[0].traction_energy
    assert claims["graph.elevation.cycles_complete"]["holds"]
