"""kite_gu.optimize.compare and scripts/compare_settings.sh: the three settings, the pooled
power (the optimizer's objective) by hand, the journal, refusals."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from mainrun import run_main

from kite_gu.apps import compare_settings
from kite_gu.core.metrics import CycleMetrics
from kite_gu.optimize import compare


def _cycle(k: int, start: float, end: float, net: float, complete: bool = True) -> CycleMetrics:
    v = {f.name: math.nan for f in dataclasses.fields(CycleMetrics)}
    v.update(cycle=k, start=start, end=end, complete=complete, net_energy=net)
    v["min_elevation"] = 0.3 + 0.1 * k
    return CycleMetrics(**v)


def test_rows_and_pooling_by_hand():
    """Two seeds: 10 kJ in 50 s + (6 kJ in 40 s, an incomplete cycle left out) -> 16 kJ /
    90 s = 177.8 W; the lowest elevation over both."""
    a = compare.row_of("paper", 5.0, 1, [_cycle(1, 0, 50, 1e4)], 1, "cycles", 1.0)
    b = compare.row_of(
        "paper", 5.0, 2, [_cycle(1, 0, 40, 6e3), _cycle(2, 40, 90, 9e3, False)], 2, "x", 1.0
    )
    assert (a["energy_j"], a["duration_s"], a["complete_cycles"]) == (1e4, 50.0, 1)
    assert (b["energy_j"], b["duration_s"], b["complete_cycles"]) == (6e3, 40.0, 1)
    p = compare.pooled([a, b])[("paper", 5.0)]
    assert p["power_w"] == pytest.approx(16e3 / 90.0)
    assert (p["complete"], p["wanted"], p["n"]) == (2, 3, 2)
    assert p["min_elevation"] == pytest.approx(0.4)
    md = compare.table([a, b], ["paper", "defaults"], [5.0])
    assert "| 5 | 177.8 (2/3) | - |" in md
    # a wing below the envelope's 0.25 rad is named in the cell
    c = compare.row_of("defaults", 5.0, 1, [_cycle(1, 0, 50, 1e4)], 1, "cycles", 1.0)
    c["min_elevation"] = 0.074
    md = compare.table([a, b, c], ["paper", "defaults"], [5.0])
    assert "| 5 | 177.8 (2/3) | 200.0 (1/1, lowest 0.074 rad) |" in md


def test_the_three_settings():
    plan = compare.Plan(Path("/nonexistent.yaml"), (5.0,), (7,))
    with pytest.raises(Exception, match="nonexistent"):
        plan.scenario("optimized", 5.0, 7)  # the schedule file is read
    paper = plan.scenario("paper", 5.0, 7)
    default = plan.scenario("defaults", 5.0, 7)
    assert paper.params.control.reeling.reel_in_schedule == "fixed"
    assert default.params.control.reeling.reel_in_schedule == "wind"
    assert paper.schedule is None and default.schedule is None
    assert (paper.params.sim.seed, paper.params.wind.speed) == (7, 5.0)
    assert paper.params.control.supervisor.cycles == 2
    with pytest.raises(ValueError, match="unknown setting"):
        plan.scenario("best", 5.0, 7)


def test_a_tiny_comparison_in_process_from_the_command_line(tmp_path):
    sched = tmp_path / "s.yaml"
    sched.write_text("schedule:\n  wind_speed: [5.0]\n  reel_out_factor: [1.6]\n")
    out = tmp_path / "cmp"
    args = ["--schedule", str(sched), "--winds", "5", "--seeds", "9", "--cycles", "1"]
    args += ["--in-process", "--set", "control.supervisor.max_length=80", "--out", str(out)]
    cmd = [sys.executable, "-m", "kite_gu.apps.compare_settings", *args]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    data = json.loads((out / "compare.json").read_text())
    rows = data["rows"]
    assert sorted(r["setting"] for r in rows) == ["defaults", "optimized", "paper"]
    for r in rows:
        assert r["complete_cycles"] == 1 and r["energy_j"] > 0.0, r
    pool = {(q["setting"], q["wind_speed"]): q for q in data["pooled"]}
    for r in rows:
        want = r["energy_j"] / r["duration_s"]
        assert pool[(r["setting"], 5.0)]["power_w"] == pytest.approx(want)
    # the factor 1.6 is flown: another flight than the defaults'
    by = {r["setting"]: r for r in rows}
    assert by["optimized"]["energy_j"] != by["defaults"]["energy_j"]
    assert (out / "power_per_wind.png").stat().st_size > 0
    assert "| 5 |" in (out / "compare.md").read_text()
    # the same again, in this process (the entry point ran above)
    again = run_main(compare_settings.main, args)
    assert again.returncode == 0 and "[compare] [" not in again.stderr  # nothing flown again
    # the journal's flights are of this plan only: another turbulence, or another schedule's
    # content for the optimized setting, is refused before anything flies
    other = run_main(compare_settings.main, [*args, "--turbulence", "0.2"])
    assert other.returncode == 2, other.stderr[-2000:]
    assert "flown with another plan (turbulence 0.1 there, 0.2 here)" in other.stderr
    sched.write_text("schedule:\n  wind_speed: [5.0]\n  reel_out_factor: [1.7]\n")
    other = run_main(compare_settings.main, args)
    assert other.returncode == 2 and "optimized at W0 5 seed 9" in other.stderr
    assert "schedule_sha256" in other.stderr and "[compare] [" not in other.stderr
    bad = run_main(compare_settings.main, ["--schedule", str(sched), "--winds", "6,5"])
    assert bad.returncode == 2 and "increasing" in bad.stderr


def test_a_row_cut_in_the_middle_is_flown_again(tmp_path):
    """The journal's last line cut (the run stopped while writing it): that flight is flown
    again, the rows before it are kept; a bad line before the last is refused."""
    sched = tmp_path / "s.yaml"
    sched.write_text("schedule:\n  wind_speed: [5.0]\n  reel_out_factor: [1.6]\n")
    plan = compare.Plan(sched, (5.0,), (1, 2), settings=("paper",))
    flown = []

    def fly(plan, s, w, seed, out):
        flown.append(seed)
        return compare.row_of(s, w, seed, [_cycle(1, 0, 50, 1e4 * seed)], 1, "cycles", 0.1)

    out = tmp_path / "cmp"
    compare.run(plan, out, fly, say=lambda t: None)
    assert flown == [1, 2]
    journal = out / "rows.jsonl"
    lines = journal.read_text().splitlines()
    journal.write_text(lines[0] + "\n" + lines[1][: len(lines[1]) // 2])
    rows = compare.run(plan, out, fly, say=lambda t: None)
    assert flown == [1, 2, 2]
    assert [r["seed"] for r in rows] == [1, 2]
    assert len(journal.read_text().splitlines()) == 2
    assert compare.pooled(rows)[("paper", 5.0)]["power_w"] == pytest.approx(3e4 / 100.0)
    journal.write_text("{cut\n" + journal.read_text())
    with pytest.raises(compare.ConfigError, match="line 1 is not a row"):
        compare.run(plan, out, fly, say=lambda t: None)
