"""The scenario options (kite_gu.scenario): one mapping to parameters for the in-process run
(scripts/run.sh, apps/cycles.py), the node graph (scripts/full_cycle.sh, kite_gu.graph.full_cycle)
and the reproduction; the per-cycle fields both write; the new metrics on a hand-made series."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from mainrun import run_main

from kite_gu import scenario
from kite_gu.apps import bag_metrics, cycles, reproduce, run_params
from kite_gu.core.errors import ConfigError
from kite_gu.core.metrics import CycleMetrics, cycle_metrics, format_table
from kite_gu.core.params import SystemParams, load_params, to_mapping
from kite_gu.graph import full_cycle

ROOT = Path(__file__).resolve().parents[2]
REF_BAG = ROOT / "bags" / "reference" / "bag"

#: a non-default value of each scenario option and the parameters it must set (nothing else)
SAMPLES = {
    "retraction": ("velocity-angle", {"control.retraction.controller": "velocity_angle"}),
    "cycles": (2, {"control.supervisor.cycles": 2}),
    "wind_speed": (6.5, {"wind.speed": 6.5}),
    "wind_direction": (0.4, {"wind.direction": 0.4, "sim.initial.phi": 0.4}),
    "reel_in_speed": (1.5, {"control.reeling.retraction_speed": -1.5}),
    "turbulence": (0.1, {"wind.turbulence_intensity": 0.1}),
    "seed": (7, {"sim.seed": 7}),
    "side": ("right", {"control.retraction.side": "right"}),
    "shear": (0.14, {"wind.shear_exponent": 0.14}),
    "veer": (0.003, {"wind.veer": 0.003}),
}


def _leaves(m, prefix=""):
    """``dotted path -> value`` of every leaf of a parameter mapping."""
    out = {}
    for k, v in m.items():
        if isinstance(v, dict):
            out.update(_leaves(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _changed(params: SystemParams) -> dict:
    base, new = _leaves(to_mapping(SystemParams())), _leaves(to_mapping(params))
    return {k: v for k, v in new.items() if v != base.get(k)}


# --------------------------------------------------------------------------------- mapping
def test_every_option_is_sampled_and_documented():
    assert set(SAMPLES) == {k for k, _, _ in scenario.OPTIONS}
    for key, _, paths in scenario.OPTIONS:
        assert set(SAMPLES[key][1]) == set(paths), key


@pytest.mark.parametrize("key", list(SAMPLES))
def test_each_option_sets_exactly_its_parameters(key):
    value, expect = SAMPLES[key]
    sc = scenario.build(**{key: value})
    assert _changed(sc.params) == expect
    assert dict(scenario.overrides(**{key: value})) == expect
    assert sc.process_faults == ()


def test_wind_speed_tells_the_controllers_nothing():
    """--wind-speed is the simulated world's: no control.* (nor estimator.*) parameter moves."""
    for w in (3.0, 4.6, 10.0):
        changed = _changed(scenario.build(wind_speed=w).params)
        assert changed == {"wind.speed": w}
        assert not [k for k in changed if k.startswith(("control.", "estimator."))]


def test_command_line_gives_the_same_parameters_as_the_keywords(tmp_path):
    args = [
        "--retraction", "velocity_angle", "--cycles", "2", "--wind-speed", "6.5",
        "--wind-direction", "0.4", "--reel-in-speed", "1.5", "--turbulence", "0.1",
        "--seed", "7", "--side", "right", "--shear", "0.14", "--veer", "0.003",
    ]  # fmt: skip
    import argparse

    ap = argparse.ArgumentParser()
    scenario.add_arguments(ap)
    sc = scenario.from_args(ap.parse_args(args))
    expect = {}
    for _, paths in SAMPLES.values():
        expect.update(paths)
    assert _changed(sc.params) == expect


def test_set_comes_after_the_options_and_faults_are_split(tmp_path):
    base = tmp_path / "base.yaml"
    base.write_text(yaml.safe_dump({"control": {"supervisor": {"cycles": 5}}}))
    sc = scenario.build(
        base,
        sets=["control.reeling.retraction_speed=-1.0", "control.retraction.side=nearest"],
        faults=["dropout:line_angles@60+1", "kill:controller_node@90"],
        reel_in_speed=2.0,
        side="left",
    )
    p = sc.params
    assert p.control.supervisor.cycles == 5  # the file's, no option given
    assert p.control.reeling.retraction_speed == -1.0  # --set wins over --reel-in-speed
    assert p.control.retraction.side == "nearest"
    assert [(f.kind, f.target, f.start) for f in p.sim.faults] == [("dropout", "line_angles", 60)]
    assert [f.text() for f in sc.process_faults] == ["kill:controller_node@90+2"]
    assert scenario.requested_reel_in_speed(p) == 1.0


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"cycles": 0}, "--cycles"),
        ({"reel_in_speed": 0.0}, "--reel-in-speed"),
        ({"reel_in_speed": math.nan}, "--reel-in-speed"),
        ({"wind_speed": 50.0}, "--wind-speed"),
        ({"wind_direction": 4.0}, "--wind-direction"),
        ({"retraction": "sideways"}, "--retraction"),
        ({"side": "up"}, "--side"),
        ({"seed": -1}, "--seed"),
        ({"turbulence": 2.0}, "--turbulence"),
        ({"veer": 1.0}, "--veer"),
        ({"sets": ["control.nope=1"]}, "control.nope"),
        ({"sets": ["novalue"]}, "--set"),
        ({"faults": ["bogus"]}, "--fault"),
        ({"base": "/nonexistent/params.yaml"}, "--params"),
        ({"sets": ["control.supervisor.min_length=500"]}, "min_length"),
    ],
)
def test_bad_values_are_refused_naming_the_option(kwargs, needle):
    with pytest.raises(ConfigError, match=needle.replace(".", r"\.")):
        scenario.build(**kwargs)


# ---------------------------------------------------------------------- command-line tools
@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--cycles", "0"], "--cycles"),
        (["--cycles", "zero"], "--cycles"),
        (["--reel-in-speed", "-1"], "--reel-in-speed"),
        (["--wind-speed", "fast"], "--wind-speed"),
        (["--wind-speed", "50"], "--wind-speed"),
        (["--retraction", "sideways"], "--retraction"),
        (["--side", "up"], "--side"),
        (["--shear", "nan"], "--shear"),
        (["--set", "control.supervisor.min_length=500"], "min_length"),
        (["--fault", "bogus"], "--fault"),
    ],
)
@pytest.mark.parametrize("tool", ["cycles", "full_cycle"])
def test_bad_options_exit_2_naming_the_option(tool, argv, needle, tmp_path):
    if tool == "cycles":
        main, argv = cycles.main, [*argv, "--out", str(tmp_path / "c"), "--duration", "1"]
    else:
        main, argv = full_cycle.main, [*argv, "--out", str(tmp_path / "g")]
    p = run_main(main, argv)
    assert p.returncode == 2
    assert needle in p.stderr
    assert not (tmp_path / "g").exists()  # nothing written


def test_in_process_run_refuses_process_faults(tmp_path, capsys):
    code = cycles.main(["--fault", "kill:controller_node@90", "--out", str(tmp_path)])
    assert code == 2
    err = capsys.readouterr().err
    assert "kill:controller_node" in err and "node graph" in err


def test_full_cycle_options_write_the_run(tmp_path):
    out = tmp_path / "run with space"
    args = full_cycle.parser().parse_args(
        ["--out", str(out), "--retraction", "velocity-angle", "--cycles", "2",
         "--wind-speed", "6", "--reel-in-speed", "2", "--fault", "kill:controller_node@90",
         "--realtime", "--compression", "zstd", "--max-sim-time", "300"]
    )  # fmt: skip
    sc, where = full_cycle.resolve(args)
    assert where == out and not out.exists()  # resolve writes nothing
    assert full_cycle.write_run(sc, where) == out.resolve()
    assert (args.compression, args.compose, args.max_sim_time) == ("zstd", False, 300.0)
    p = load_params(out / "params.yaml")
    assert p.control.retraction.controller == "velocity_angle"
    assert p.control.supervisor.cycles == 2
    assert p.wind.speed == 6.0 and p.control.reeling.retraction_speed == -2.0
    assert p.sim.mode == "realtime"
    assert [f.text() for f in sc.process_faults] == ["kill:controller_node@90+2"]
    assert (out / "process_faults.txt").read_text() == "kill:controller_node@90+2\n"
    assert (out / "logs").is_dir()
    # an existing bag is refused, as is --compose with a process fault
    (out / "bag").mkdir()
    assert full_cycle.main(["--out", str(out)]) == 2
    assert (
        full_cycle.main(
            ["--out", str(tmp_path / "c"), "--compose", "--fault", "stop:reeling_node@5+1"]
        )
        == 2
    )
    assert not (tmp_path / "c").exists()


def test_full_cycle_help_names_the_scenario_and_graph_options():
    plain = subprocess.run(
        [sys.executable, "-m", "kite_gu.graph.full_cycle", "--help"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert plain.returncode == 0, plain.stderr
    for opt in ("--wind-speed", "--reel-in-speed", "--veer", "--realtime", "--compose"):
        assert opt in plain.stdout


@pytest.mark.parametrize("script", ["run.sh", "full_cycle.sh"])
def test_help_of_both_scripts(script):
    env = {**os.environ, "KITE_CACHE_DIR": os.environ.get("KITE_CACHE_DIR", "/tmp/kcache")}
    proc = subprocess.run(
        ["bash", str(ROOT / "scripts" / script), "--help"],
        capture_output=True, text=True, timeout=600, env=env,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    for _, flag, _ in scenario.OPTIONS:
        assert flag in proc.stdout, (script, flag)
    for flag in ("--params", "--set", "--fault", "--out"):
        assert flag in proc.stdout
    assert ("--realtime" in proc.stdout) == (script == "full_cycle.sh")
    assert ("--duration" in proc.stdout) == (script == "run.sh")
    assert "--controller" not in proc.stdout  # the hidden old name


def test_old_controller_option_still_works(tmp_path):
    """--controller, the former name of --retraction, is a hidden alias."""
    assert (
        cycles.main(["--controller", "velocity_angle", "--duration", "1", "--out", str(tmp_path)])
        == 0
    )
    assert json.loads((tmp_path / "metrics.json").read_text())["controller"] == "velocity_angle"


def test_run_params_keeps_working(tmp_path):
    out, pf = tmp_path / "p.yaml", tmp_path / "pf.txt"
    code = run_params.main(
        ["--out", str(out), "--set", "control.supervisor.cycles=2", "--fault",
         "kill:controller_node@5", "--process-faults", str(pf)]
    )  # fmt: skip
    assert code == 0
    assert load_params(out).control.supervisor.cycles == 2
    assert pf.read_text() == "kill:controller_node@5+2\n"
    assert run_params.main(["--out", str(out), "--set", "control.nope=1"]) == 2
    assert run_params.main(["--out", str(out), "--fault", "kill:controller_node@5"]) == 2


def test_reproduce_overrides_are_the_scenario_mapping():
    assert reproduce._run_overrides("velocity_angle", 1, wind_speed=4.0) == scenario.overrides(
        retraction="velocity_angle", cycles=1, wind_speed=4.0
    )
    assert reproduce._run_overrides("elevation", 3, seed=4) == scenario.overrides(
        retraction="elevation", cycles=3, turbulence=reproduce.TURBULENCE_INTENSITY, seed=4
    )
    # no sweep sets a control parameter from the wind
    for task in reproduce.make_tasks(reproduce.FULL):
        if task.key[0] == "wind":
            base = reproduce._run_overrides(task.key[1], 1)
            ctrl = [ov for ov in task.overrides if ov[0].startswith("control.")]
            assert ctrl == [ov for ov in base if ov[0].startswith("control.")]
            reproduce.build_params(task.overrides)  # every override exists


# ------------------------------------------------------------------------ per-cycle fields
def _hand_series():
    """Two cycles, one sample per second: traction 0-3 s, transition 4-6 s, retraction 7-9 s,
    traction 10-11 s (the second cycle, no retraction)."""
    t = np.arange(12.0)
    phase = np.array(["traction"] * 4 + ["transition"] * 3 + ["retraction"] * 3 + ["traction"] * 2)
    power = np.array([100.0] * 4 + [-50.0] * 3 + [-200.0] * 3 + [100.0] * 2)
    force = np.array([400.0] * 4 + [300.0] * 3 + [100.0] * 3 + [400.0] * 2)
    reel_in = np.array([np.nan] * 7 + [2.0, np.nan, 3.0] + [np.nan] * 2)
    reel_speed = np.array([1.0] * 4 + [0.0] * 3 + [-1.0, -2.0, -3.0] + [1.0] * 2)
    z = np.zeros_like(t)
    return t, phase, power, force, reel_in, reel_speed, z


def test_new_metric_fields_hand_computed():
    t, phase, power, force, reel_in, reel_speed, z = _hand_series()
    c1, c2 = cycle_metrics(
        t, phase, 1.0 + z, z, 100 + z, force, power, 1.0, 0.0,
        reel_in_speed=reel_in, reel_speed=reel_speed,
    )  # fmt: skip
    # energies (trapezoids through the first sample after each run, 1 s steps):
    # traction [100, 100, 100, 100, -50]: 300 + 25 = 325 J
    # transition [-50, -50, -50, -200]: -100 - 125 = -225 J (out, so 225 J spent)
    # retraction [-200, -200, -200, 100]: -400 - 50 = -450 J (retraction_energy = 450 J in)
    assert c1.traction_energy == pytest.approx(325.0)
    assert c1.transition_energy == pytest.approx(-225.0)
    assert c1.retraction_energy == pytest.approx(450.0)
    assert c1.retraction_cost == pytest.approx(450.0 + 225.0)
    assert c1.retraction_cost_share == pytest.approx(675.0 / 325.0)
    assert c1.force_ratio == pytest.approx(100.0 / 400.0)
    assert c1.reel_in_speed_set == pytest.approx(2.5)  # mean of 2 and 3; the NaN sample skipped
    assert c1.reel_in_speed_mean == pytest.approx(2.0)  # -(-1 - 2 - 3) / 3
    # the second cycle has no retraction: no ratio, cost or speeds
    for k in ("force_ratio", "retraction_cost", "retraction_cost_share", "reel_in_speed_set"):
        assert math.isnan(getattr(c2, k)), k
    # without the optional series (an old bag): NaN speeds, the rest as before
    d1, _ = cycle_metrics(t, phase, 1.0 + z, z, 100 + z, force, power, 1.0, 0.0)
    assert math.isnan(d1.reel_in_speed_set) and math.isnan(d1.reel_in_speed_mean)
    assert d1.retraction_cost == c1.retraction_cost and d1.force_ratio == c1.force_ratio
    text = format_table([c1, c2])
    for head in ("F_re/F_tr", "v_in m/s", "cost/E_out"):
        assert head in text
    assert "0.25" in text.splitlines()[1] and "2.00" in text.splitlines()[1]


def test_cycles_and_bag_metrics_write_the_same_fields(tmp_path):
    """metrics.json of the in-process run and of a graph run's bag: the same per-cycle keys
    (every CycleMetrics field) and the requested reel-in speed at top level."""
    if not (REF_BAG / "metadata.yaml").is_file():
        pytest.skip("no reference bag")
    ip = tmp_path / "inproc"
    assert cycles.main(["--cycles", "1", "--reel-in-speed", "2", "--out", str(ip)]) == 0
    m_ip = json.loads((ip / "metrics.json").read_text())
    # the reference bag, beside parameters this version loads
    run = tmp_path / "graph"
    run.mkdir()
    (run / "bag").symlink_to(REF_BAG)
    (run / "params.yaml").write_text(scenario.params_yaml(SystemParams(), "test"))
    code = bag_metrics.main([str(run / "bag"), "--out", str(run / "metrics.json")])
    assert code in (0, 1)
    m_bag = json.loads((run / "metrics.json").read_text())
    fields = set(CycleMetrics.__dataclass_fields__)
    assert m_ip["cycles"] and m_bag["cycles"]
    for c in m_ip["cycles"] + m_bag["cycles"]:
        assert set(c) == fields
    assert m_ip["reel_in_speed_requested"] == 2.0
    assert m_bag["reel_in_speed_requested"] == 2.5
    c = m_ip["cycles"][0]
    assert 0.0 < c["reel_in_speed_set"] <= 2.0 + 1e-9
    assert c["reel_in_speed_mean"] > 0.0
    assert m_bag["cycles"][0]["reel_in_speed_mean"] > 0.0
