"""Settings compared at several winds on seeds the optimization did not use (issue 14 point 5).

Three settings of the ground unit, each flown at every wind speed and seed, through the node
graph (:func:`kite_gu.graph.full_cycle.run`, what ``scripts/full_cycle.sh`` runs: the settings
are read by the nodes as on a real ground unit) or in-process (:mod:`kite_gu.core.runner`):

* ``optimized``: the defaults with a settings schedule (``--schedule``), which the supervisor
  interpolates on its estimated wind at every traction start;
* ``paper``: the paper's settings: tether 50-150 m, reel-in requested 2.5 m/s and flown as
  requested (``control.reeling.reel_in_schedule = fixed``: the paper's constant reel-in torque
  reference), theta_ref 1 rad, the reel-out law of ``eqn:T_mot_opt`` (factor 1); where the
  paper gives no value (the traction's targets, the transition's ramp) today's defaults;
* ``defaults``: today's defaults (the paper's values where it gives them, and the reel-in
  speed scheduled on the wind estimate, ``reel_in_schedule = wind``).

The power of a setting at a wind is the optimizer's objective (:mod:`.objective`): the net
energy of the complete cycles over their duration, pooled over the seeds.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from kite_gu import scenario
from kite_gu.core.errors import ConfigError
from kite_gu.core.metrics import CycleMetrics

from .objective import _min_elevation, cycle_energy

SETTINGS: dict[str, tuple[str, ...]] = {
    "optimized": (),
    "paper": ("control.reeling.reel_in_schedule=fixed",),
    "defaults": (),
}
"""setting -> its ``--set`` items (``optimized`` adds the schedule)"""


@dataclass(frozen=True)
class Plan:
    """What to fly: the settings at each wind and seed."""

    schedule: Path
    winds: tuple[float, ...]
    seeds: tuple[int, ...]
    turbulence: float = 0.1
    cycles: int = 2
    settings: tuple[str, ...] = tuple(SETTINGS)
    sets: tuple[str, ...] = ()
    """``KEY=VALUE`` items for every setting (the simulated world, a fixed parameter)"""

    def flights(self) -> list[tuple[str, float, int]]:
        return [(s, w, k) for w in self.winds for s in self.settings for k in self.seeds]

    def flown_with(self, setting: str, mode: str) -> dict[str, Any]:
        """What a flight of ``setting`` depends on besides its wind and seed (kept in its row,
        so a resumed comparison never pools flights of another plan): the turbulence, the
        cycles, the ``--set`` items, graph or in-process, and the schedule's content."""
        fw: dict[str, Any] = {
            "turbulence": self.turbulence,
            "cycles": self.cycles,
            "sets": list(self.sets),
            "mode": mode,
        }
        if setting == "optimized":
            fw["schedule_sha256"] = hashlib.sha256(self.schedule.read_bytes()).hexdigest()
        return fw

    def scenario(self, setting: str, wind: float, seed: int) -> scenario.Scenario:
        if setting not in SETTINGS:
            raise ValueError(f"unknown setting {setting!r} (one of {', '.join(SETTINGS)})")
        return scenario.build(
            None,
            (*self.sets, *SETTINGS[setting]),
            schedule=self.schedule if setting == "optimized" else None,
            wind_speed=wind,
            turbulence=self.turbulence,
            seed=seed,
            cycles=self.cycles,
        )


def row_of(
    setting: str,
    wind: float,
    seed: int,
    cycles: Sequence[CycleMetrics],
    wanted: int,
    ended: str,
    wall: float,
) -> dict[str, Any]:
    """One flight's row: its complete cycles' energy and time (the objective's)."""
    energy, duration, n = cycle_energy(cycles)
    low = [c.min_elevation for c in cycles if math.isfinite(c.min_elevation)]
    return {
        "setting": setting,
        "wind_speed": wind,
        "seed": seed,
        "energy_j": energy,
        "duration_s": duration,
        "complete_cycles": n,
        "wanted_cycles": wanted,
        "min_elevation": min(low) if low else math.nan,
        "ended": ended,
        "wall_s": wall,
    }


def fly_in_process(plan: Plan, setting: str, wind: float, seed: int, out: Path) -> dict:
    """One flight in-process (the core, no graph)."""
    from kite_gu.core import runner

    from .objective import CYCLE_TIME_LIMIT

    sc = plan.scenario(setting, wind, seed)
    t0 = time.perf_counter()
    res = runner.run(sc.params, duration=CYCLE_TIME_LIMIT * plan.cycles, schedule=sc.schedule)
    return row_of(setting, wind, seed, res.cycles, plan.cycles, res.ended, time.perf_counter() - t0)


def fly_graph(plan: Plan, setting: str, wind: float, seed: int, out: Path) -> dict:
    """One flight through the node graph into ``out`` (its bag, metrics.json, logs)."""
    from kite_gu.graph import full_cycle

    sc = plan.scenario(setting, wind, seed)
    d = full_cycle.write_run(sc, out)
    t0 = time.perf_counter()
    with (d / "full_cycle.log").open("w") as log:

        def say(text: str) -> None:
            log.write(text + "\n")
            log.flush()

        res = full_cycle.run(sc, d, full_cycle.Options(), say=say)
    wall = time.perf_counter() - t0
    metrics = d / "metrics.json"
    cycles: list[CycleMetrics] = []
    ended = f"exit {res.code}"
    if metrics.exists():
        m = json.loads(metrics.read_text())
        cycles = [CycleMetrics(**c) for c in m.get("cycles", [])]
        if not m.get("within_safety_bounds", False):
            ended += ", outside the safety bounds"
    row = row_of(setting, wind, seed, cycles, plan.cycles, ended, wall)
    row["dir"] = str(d)
    return row


def pooled(rows: Sequence[dict]) -> dict[tuple[str, float], dict[str, Any]]:
    """``{(setting, wind): {power_w, complete, wanted, min_elevation, seeds}}`` over seeds."""
    out: dict[tuple[str, float], dict[str, Any]] = {}
    for r in rows:
        p = out.setdefault(
            (r["setting"], r["wind_speed"]),
            {"energy_j": 0.0, "duration_s": 0.0, "complete": 0, "wanted": 0, "low": [], "n": 0},
        )
        p["energy_j"] += r["energy_j"]
        p["duration_s"] += r["duration_s"]
        p["complete"] += r["complete_cycles"]
        p["wanted"] += r["wanted_cycles"]
        p["n"] += 1
        if math.isfinite(r["min_elevation"]):
            p["low"].append(r["min_elevation"])
    for p in out.values():
        p["power_w"] = p["energy_j"] / p["duration_s"] if p["duration_s"] > 0.0 else math.nan
        p["min_elevation"] = min(p.pop("low"), default=math.nan)
    return out


def below_envelope(p: dict[str, Any]) -> bool:
    """The pooled cell's wing went below the envelope's minimum elevation (0.25 rad)."""
    return math.isfinite(p["min_elevation"]) and p["min_elevation"] < _min_elevation()


def table(rows: Sequence[dict], settings: Sequence[str], winds: Sequence[float]) -> str:
    """Markdown: mean power per wind and setting, with the complete cycles, and the lowest
    elevation where it is below the envelope's minimum."""
    pool = pooled(rows)
    head = "| W0 [m/s] | " + " | ".join(f"{s} [W] (cycles)" for s in settings) + " |"
    lines = [head, "|---|" + "---|" * len(settings)]
    for w in winds:
        cells = []
        for s in settings:
            p = pool.get((s, w))
            if p is None:
                cells.append("-")
                continue
            power = "no complete cycle" if math.isnan(p["power_w"]) else f"{p['power_w']:.1f}"
            low = f", lowest {p['min_elevation']:.3f} rad" if below_envelope(p) else ""
            cells.append(f"{power} ({p['complete']}/{p['wanted']}{low})")
        lines.append(f"| {w:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def figure(rows: Sequence[dict], settings: Sequence[str], winds: Sequence[float], path: Path):
    """Mean power per wind speed, one line per setting (incomplete cycles marked)."""
    from kite_gu.analysis.figures import figure as make

    pool = pooled(rows)
    fig = make(6.4, 4.0)
    ax = fig.add_subplot(1, 1, 1)
    for s, marker in zip(settings, "os^", strict=False):
        ps = [pool.get((s, w), {}).get("power_w", math.nan) for w in winds]
        ax.plot(winds, ps, marker=marker, label=s)
        for w in winds:
            p = pool.get((s, w))
            notes = []
            if p is not None and p["complete"] < p["wanted"]:
                notes.append(f"{p['complete']}/{p['wanted']}")
            if p is not None and below_envelope(p):
                notes.append(f"lowest {p['min_elevation']:.2f} rad")
            if notes:
                y = p["power_w"] if math.isfinite(p["power_w"]) else 0.0
                ax.annotate(
                    ", ".join(notes),
                    (w, y),
                    textcoords="offset points",
                    xytext=(4, -12),
                    fontsize=8,
                )
    ax.set_xlabel("wind speed W0 at the anemometer [m/s]")
    ax.set_ylabel("mean cycle power, net [W]")
    ax.set_title(
        f"held-out seeds; n/m: complete cycles where not all; lowest elevation where below "
        f"{_min_elevation():g} rad",
        fontsize=9,
    )
    ax.legend()
    ax.grid(True, alpha=0.3)
    fig.savefig(path, dpi=120)
    return fig


def read_rows(journal: Path) -> list[dict]:
    """The rows of ``journal`` (none if it does not exist). A last line cut in the middle (the
    run stopped while writing it) is dropped from the file, so its flight is flown again; a bad
    line before the last is refused."""
    if not journal.exists():
        return []
    lines = journal.read_text().splitlines()
    rows = []
    for i, line in enumerate(lines):
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            if i < len(lines) - 1:
                raise ConfigError(f"{journal}: line {i + 1} is not a row: {line[:60]!r}") from None
            journal.write_text("".join(x + "\n" for x in lines[:i]))
    return rows


def _check_plan(rows: Sequence[dict], flown_with: dict[str, dict], journal: Path) -> None:
    """Refuse a journal whose flights of this plan's settings were flown with another plan
    (``flown_with``: setting -> :meth:`Plan.flown_with`)."""
    for r in rows:
        if r["setting"] not in flown_with:
            continue
        want = flown_with[r["setting"]]
        got = r.get("flown_with")
        if got != want:
            diff = (
                "no record of what it was flown with"
                if got is None
                else ", ".join(
                    f"{k} {got.get(k)!r} there, {v!r} here"
                    for k, v in want.items()
                    if got.get(k) != v
                )
            )
            raise ConfigError(
                f"{journal}: {r['setting']} at W0 {r['wind_speed']:g} seed {r['seed']} was "
                f"flown with another plan ({diff}); use another --out"
            )


def run(
    plan: Plan,
    out: Path,
    fly: Callable[[Plan, str, float, int, Path], dict] = fly_graph,
    say: Callable[[str], None] = print,
) -> list[dict]:
    """Fly the plan into ``out`` (a flight already in ``out/rows.jsonl`` is not flown again;
    one of another plan there is refused, :class:`ConfigError`), then write
    ``out/compare.json``, ``out/compare.md`` and ``out/power_per_wind.png``."""
    out.mkdir(parents=True, exist_ok=True)
    journal = out / "rows.jsonl"
    mode = "in-process" if fly is fly_in_process else "graph"
    rows = read_rows(journal)
    flown_with = {s: plan.flown_with(s, mode) for s in plan.settings}  # the schedule read once
    _check_plan(rows, flown_with, journal)
    done = {(r["setting"], r["wind_speed"], r["seed"]) for r in rows}
    t0 = time.perf_counter()
    todo = [f for f in plan.flights() if f not in done]
    for k, (s, w, seed) in enumerate(todo, 1):
        r = fly(plan, s, w, seed, out / f"{s}_w{w:g}_s{seed}")
        r["flown_with"] = flown_with[s]
        rows.append(r)
        with journal.open("a") as fh:
            fh.write(json.dumps(r, allow_nan=True) + "\n")
        power = r["energy_j"] / r["duration_s"] if r["duration_s"] > 0 else math.nan
        say(
            f"[{k}/{len(todo)}] {s} W0 {w:g} seed {seed}: {power:.1f} W, "
            f"{r['complete_cycles']}/{r['wanted_cycles']} cycles, {r['ended']}, "
            f"{r['wall_s']:.0f} s"
        )
    wall = time.perf_counter() - t0
    wanted = set(plan.flights())
    rows = [r for r in rows if (r["setting"], r["wind_speed"], r["seed"]) in wanted]
    (out / "compare.md").write_text(table(rows, plan.settings, plan.winds))
    pool = pooled(rows)
    (out / "compare.json").write_text(
        json.dumps(
            {
                "winds": list(plan.winds),
                "seeds": list(plan.seeds),
                "turbulence": plan.turbulence,
                "cycles": plan.cycles,
                "schedule": str(plan.schedule),
                "pooled": [{"setting": s, "wind_speed": w, **p} for (s, w), p in pool.items()],
                "rows": rows,
                "wall_time_s": wall,
            },
            indent=2,
            allow_nan=True,
        )
        + "\n"
    )
    figure(rows, plan.settings, plan.winds, out / "power_per_wind.png")
    return rows
