"""The sweep runner (kite_gu.analysis.sweep, behind analysis.progress.run_parallel): a Dask
cluster, local or at a scheduler's address, gives the same results as the serial in-process
run, every result reaches the callback, and a task's exception comes out as it was raised."""

from __future__ import annotations

import functools
import io
import json
import logging
import os
import sys

import pytest

from kite_gu.analysis.progress import Progress, run_parallel
from kite_gu.analysis.report import json_safe
from kite_gu.apps import envelope as env

#: a real sweep: envelope cells flown for 5 s of simulated time each
CELLS = env.quick_cells()[:4]
FLY = functools.partial(env.fly_cell, setup=env.Setup(duration=5.0))


def boom(x: int) -> int:
    """A sweep function that fails on one item (module level: the workers import it)."""
    if x == 2:
        raise ValueError(f"no square for {x}")
    return x * x


def _sweep(fn, items, **kw) -> tuple[dict[int, object], list[int], Progress]:
    """Run ``items`` through run_parallel; the results by index, the indices in the order the
    callback saw them, and the bar (advanced by the callback, as the apps do)."""
    got: dict[int, object] = {}
    seen: list[int] = []
    bar = Progress(len(items), len(items), stream=io.StringIO(), live=False)

    def on_result(i: int, res: object) -> None:
        seen.append(i)
        got[i] = res
        bar.advance(1.0, f"item {i}")

    run_parallel(fn, items, on_result=on_result, bar=bar, **kw)
    return got, seen, bar


def _canon(rows: dict[int, object]) -> dict[int, str]:
    """A row's values without its wall time, NaN-safe for ==."""
    out = {}
    for i, row in rows.items():
        assert isinstance(row, dict) and "error" not in row, row
        kept = {k: v for k, v in row.items() if k != "wall_s"}
        out[i] = json.dumps(json_safe(kept), sort_keys=True)
    return out


@pytest.fixture(scope="module")
def serial() -> dict[int, str]:
    got, seen, _ = _sweep(FLY, CELLS, jobs=1)
    assert seen == list(range(len(CELLS)))  # in process, in order
    return _canon(got)


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        scheduler_kwargs={"dashboard_address": ":0"},
        silence_logs=logging.CRITICAL,
    ) as c:
        yield c


def _check_same(got, seen, bar, serial) -> None:
    assert sorted(seen) == list(range(len(CELLS)))  # every item, once
    assert bar.done == len(CELLS)
    assert len(bar.stream.getvalue().splitlines()) == len(CELLS)  # one line per advance
    assert _canon(got) == serial


def test_serial_path_runs_in_order_and_raises_the_tasks_exception():
    got, seen, bar = _sweep(boom, [0, 1], jobs=1)
    assert got == {0: 0, 1: 1} and seen == [0, 1]
    seen2: list[int] = []
    with pytest.raises(ValueError, match="no square for 2"):
        run_parallel(boom, [0, 1, 2, 3], 1, lambda i, r: seen2.append(i), bar)
    assert seen2 == [0, 1]  # in process: what came before, nothing after


@pytest.mark.slow
def test_scheduler_address_gives_the_serial_results(cluster, serial):
    got, seen, bar = _sweep(FLY, CELLS, jobs=2, scheduler=cluster.scheduler_address)
    _check_same(got, seen, bar, serial)


@pytest.mark.slow
def test_default_local_cluster_gives_the_serial_results(serial):
    got, seen, bar = _sweep(FLY, CELLS, jobs=2)
    _check_same(got, seen, bar, serial)


@pytest.mark.slow
def test_the_default_local_clusters_workers_start_with_the_closed_loop_loaded(monkeypatch):
    """Its workers are forked from a server that flew sweep_worker's warm-up (not spawned by
    this process): a task sent by value finds the model's kernels compiled before it ran any,
    and the environment of this process at the sweep (not the server's from its start)."""
    monkeypatch.setenv("KITE_SWEEP_TEST", f"env of {os.getpid()}")

    def probe(_):  # nested: pickled by value, nothing imported for it
        model = sys.modules.get("kite_gu.core.model")
        compiled = model is not None and len(model.step.signatures) > 0
        return os.getppid(), compiled, os.environ.get("KITE_SWEEP_TEST")

    got, _, _ = _sweep(probe, [0, 1, 2, 3], jobs=2)
    assert len(got) == 4
    for parent, compiled, environ in got.values():
        assert parent != os.getpid()  # the server's child, not ours
        assert compiled
        assert environ == f"env of {os.getpid()}"


@pytest.mark.slow
def test_a_tasks_exception_is_raised_as_in_process(cluster):
    with pytest.raises(ValueError) as direct:
        boom(2)
    seen: list[int] = []
    bar = Progress(5, 5, stream=io.StringIO(), live=False)
    with pytest.raises(ValueError) as remote:
        run_parallel(
            boom, [0, 1, 2, 3, 4], 2, lambda i, r: seen.append(i), bar, cluster.scheduler_address
        )
    assert type(remote.value) is type(direct.value)
    assert str(remote.value) == str(direct.value) == "no square for 2"
    assert 2 not in seen  # the failed item gets no result
    # the cluster is still usable afterwards (the rest was cancelled, not left running)
    got, seen2, _ = _sweep(boom, [0, 1, 3], jobs=2, scheduler=cluster.scheduler_address)
    assert got == {0: 0, 1: 1, 2: 9} and sorted(seen2) == [0, 1, 2]
