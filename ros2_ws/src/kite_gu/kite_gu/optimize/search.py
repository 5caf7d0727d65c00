"""CMA-ES over the settings, its evaluations on the sweep runner, resumable from a journal.

The ``cma`` library's :class:`cma.CMAEvolutionStrategy` searches the unit cube of the
decision variables (:mod:`.variables`; bounds ``[0, 1]``, its own seed, so a search is the same
search every time). Each generation's settings times the turbulence seeds are the items of one
sweep (:func:`kite_gu.analysis.sweep.sweep_session`: one local Dask cluster for the whole
search, or a remote one at ``scheduler``), pooled per setting (:func:`.objective.combine`),
and told to the strategy by their scores.

The journal (``journal.jsonl``) is written as the search goes: a header with the setup, then one
line per flown seed of a setting (generation, settings, seed, result). A search started again
on the same journal replays it: the strategy asks the same settings in the same order, and
every seed already in the journal is taken from it instead of flown again, so an interrupted
search goes on where it stopped and ends where an uninterrupted one would. A journal of another
setup (wind, seeds, variables, strategy options) is refused, naming what differs.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kite_gu.core.errors import ConfigError
from kite_gu.core.params import SystemParams, to_mapping

from . import objective as obj
from . import variables as var

JOURNAL_VERSION = 1


@dataclass(frozen=True)
class Setup:
    """What makes two searches the same search."""

    base: SystemParams
    """the scenario (wind, turbulence intensity, cycles per evaluation)"""
    seeds: tuple[int, ...]
    generations: int
    popsize: int
    sigma0: float = 0.25
    """initial step size in the unit cube"""
    cma_seed: int = 1
    x0: tuple[float, ...] | None = None
    """the start (default: the base parameters' settings)"""
    variables: tuple[var.Variable, ...] = var.VARIABLES

    def __post_init__(self) -> None:
        if not self.seeds:
            raise ConfigError("at least one turbulence seed is needed")
        if self.generations < 1:
            raise ConfigError(f"generations must be >= 1, got {self.generations}")
        if self.popsize < 2:
            raise ConfigError(f"popsize must be >= 2, got {self.popsize}")
        if not 0.0 < self.sigma0 <= 1.0:
            raise ConfigError(f"sigma0 must be in (0, 1] (the unit cube), got {self.sigma0}")
        var.check_bounds(self.variables)

    def start(self) -> np.ndarray:
        x0 = self.x0 if self.x0 is not None else var.values(self.base, self.variables)
        lo = np.array([v.lower for v in self.variables])
        hi = np.array([v.upper for v in self.variables])
        return np.clip(np.asarray(x0, dtype=float), lo, hi)

    def header(self) -> dict[str, Any]:
        """The journal's first line: everything a resumed search must share."""
        import cma

        return {
            "journal": JOURNAL_VERSION,
            "base": to_mapping(self.base),
            "seeds": list(self.seeds),
            "popsize": self.popsize,
            "sigma0": self.sigma0,
            "cma_seed": self.cma_seed,
            "x0": [float(v) for v in self.start()],
            "variables": [[v.name, v.path, v.lower, v.upper] for v in self.variables],
            "cma": cma.__version__,
        }


@dataclass
class Result:
    """A search's outcome."""

    start: obj.Evaluation
    """the start setting (generation 0)"""
    best: obj.Evaluation
    history: list[list[obj.Evaluation]] = field(default_factory=list)
    """the evaluations of each generation (the start first)"""
    flown: int = 0
    """seeds flown by this call (the rest came from the journal)"""
    reused: int = 0


def _key(x: Sequence[float], seed: int) -> str:
    return json.dumps([[float(v) for v in x], int(seed)])


class Journal:
    """The search's journal file (see the module docstring)."""

    def __init__(self, path: Path, header: dict[str, Any]):
        self.path = Path(path)
        self.rows: dict[str, dict[str, Any]] = {}
        if self.path.exists():
            lines = self.path.read_text().splitlines()
            if not lines:
                raise ConfigError(f"{self.path}: an empty journal (remove it to start anew)")
            try:
                head = json.loads(lines[0])
            except json.JSONDecodeError as exc:
                raise ConfigError(f"{self.path}: line 1 is not JSON ({exc})") from None
            if diff := [k for k in header if head.get(k) != header[k]]:
                raise ConfigError(
                    f"{self.path} is the journal of another search ({', '.join(diff)} differ): "
                    "give another output directory, or the same options"
                )
            for n, line in enumerate(lines[1:], start=2):
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:
                    if n == len(lines):  # cut while written: flown again
                        break
                    raise ConfigError(f"{self.path}: line {n} is not JSON") from None
                self.rows[_key(row["x"], row["seed"])] = row
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.path.write_text(json.dumps(header) + "\n")

    def get(self, x: Sequence[float], seed: int) -> dict[str, Any] | None:
        return self.rows.get(_key(x, seed))

    def add(self, generation: int, row: dict[str, Any]) -> None:
        row = {"generation": generation, **row}
        self.rows[_key(row["x"], row["seed"])] = row
        with open(self.path, "a") as fh:
            fh.write(json.dumps(row) + "\n")


def _evaluate(
    setup: Setup,
    generation: int,
    xs: Sequence[np.ndarray],
    journal: Journal,
    run: Callable[..., None],
    say: Callable[[str], None],
    counts: dict[str, int],
) -> list[obj.Evaluation]:
    """The evaluations of settings ``xs``: journal rows where there are, the rest flown."""
    from kite_gu.analysis.progress import Progress

    xs = [tuple(float(v) for v in x) for x in xs]
    jobs = []
    for x in xs:
        for s in setup.seeds:
            if journal.get(x, s) is None:
                jobs.append(obj.Job(setup.base, x, s, setup.variables))
    counts["reused"] += len(xs) * len(setup.seeds) - len(jobs)
    if jobs:
        # each setting's reel-in table first (one job per setting), then every seed reads it
        # from the disk cache: otherwise two workers solve the same table side by side
        firsts = list({j.x: j for j in jobs}.values())
        bar = Progress(
            len(firsts), len(firsts), prefix=f"[optimize] generation {generation} tables: "
        )
        run(obj.prepare, firsts, lambda i, wall: bar.advance(1.0, f"{wall:.1f} s"), bar)
        bar = Progress(len(jobs), len(jobs), prefix=f"[optimize] generation {generation}: ")

        def done(i: int, row: dict[str, Any]) -> None:
            journal.add(generation, row)
            counts["flown"] += 1
            bar.advance(1.0, f"seed {row['seed']}, {row['wall_s']:.1f} s")

        run(obj.fly, jobs, done, bar)
    out = [obj.combine(x, [journal.get(x, s) for s in setup.seeds]) for x in xs]
    best = min(out, key=lambda e: e.score)
    feas = sum(e.feasible for e in out)
    say(
        f"generation {generation}: best {best.power:.1f} W"
        + ("" if best.feasible else f" (infeasible: {best.why()})")
        + f", {feas} of {len(out)} feasible"
    )
    return out


def optimize(
    setup: Setup,
    journal_path: str | Path,
    jobs: int = 2,
    scheduler: str | None = None,
    say: Callable[[str], None] | None = None,
) -> Result:
    """Run (or resume) the search of ``setup``, journalled at ``journal_path``."""
    import cma

    from kite_gu.analysis.sweep import sweep_session

    say = say or (lambda text: None)
    journal = Journal(Path(journal_path), setup.header())
    x0 = setup.start()
    u0 = var.encode(x0, setup.variables)
    es = cma.CMAEvolutionStrategy(
        list(u0),
        setup.sigma0,
        {
            "bounds": [0.0, 1.0],
            "popsize": setup.popsize,
            "seed": setup.cma_seed,
            "verbose": -9,
            "maxiter": setup.generations,
        },
    )
    counts = {"flown": 0, "reused": 0}
    history: list[list[obj.Evaluation]] = []
    with sweep_session(jobs, scheduler, preload=(obj.__name__,)) as run:
        start = _evaluate(setup, 0, [x0], journal, run, say, counts)[0]
        history.append([start])
        best = start
        for g in range(1, setup.generations + 1):
            us = es.ask()
            xs = [var.decode(u, setup.variables) for u in us]
            evals = _evaluate(setup, g, xs, journal, run, say, counts)
            es.tell(us, [e.score for e in evals])
            history.append(evals)
            gen_best = min(evals, key=lambda e: e.score)
            if gen_best.score < best.score:
                best = gen_best
    return Result(start, best, history, counts["flown"], counts["reused"])


def held_out(
    setup: Setup,
    xs: Sequence[Sequence[float]],
    seeds: Sequence[int],
    jobs: int = 2,
    scheduler: str | None = None,
) -> list[obj.Evaluation]:
    """Settings ``xs`` flown on ``seeds`` the search did not use (not journalled): how the
    found setting does on gust patterns it was not tuned to."""
    from kite_gu.analysis.progress import Progress
    from kite_gu.analysis.sweep import sweep_session

    if used := sorted(set(seeds) & set(setup.seeds)):
        raise ConfigError(f"held-out seeds {used} were used by the search")
    xs = [tuple(float(v) for v in x) for x in xs]
    jobs_ = [obj.Job(setup.base, x, s, setup.variables) for x in xs for s in seeds]
    rows: dict[int, dict[str, Any]] = {}
    bar = Progress(len(jobs_), len(jobs_), prefix="[optimize] held-out seeds: ")

    def done(i: int, row: dict[str, Any]) -> None:
        rows[i] = row
        bar.advance(1.0, f"seed {row['seed']}, {row['wall_s']:.1f} s")

    with sweep_session(jobs, scheduler, preload=(obj.__name__,)) as run:
        run(obj.fly, jobs_, done, bar)
    n = len(seeds)
    return [obj.combine(x, [rows[k * n + j] for j in range(n)]) for k, x in enumerate(xs)]


def improvement(result: Result) -> float:
    """[W] how much the best setting nets over the start (NaN if either is infeasible)."""
    if not (result.best.feasible and result.start.feasible):
        return math.nan
    return result.best.power - result.start.power
