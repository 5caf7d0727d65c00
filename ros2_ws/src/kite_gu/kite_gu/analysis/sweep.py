"""One sweep runner for the reproduction, the envelope and any later Monte Carlo.

``run_sweep(fn, items, jobs, on_result, bar, scheduler=None)`` computes ``fn(item)`` for each
item and hands each result to ``on_result(index, result)`` as soon as it is done (completion
order), on a Dask ``distributed`` cluster:

* ``scheduler=None`` and ``jobs > 1``: a ``distributed.LocalCluster`` made for this call,
  ``jobs`` worker processes of one thread each, no dashboard, its logs silenced (a failed
  task is reported by its exception, below); its workers are forked from a server process
  that imported the closed loop and ``fn``'s module once (:func:`_forkserver`);
* ``scheduler="tcp://host:port"``: a ``distributed.Client`` to a cluster that runs already
  (``dask scheduler`` and ``dask worker tcp://host:port`` started with this project's
  environment, e.g. after ``source env.sh``: the workers import ``kite_gu``); ``jobs`` is then
  unused, the cluster's workers decide the parallelism;
* ``scheduler=None`` and ``jobs <= 1``: in this process, one item after the other, in order
  (no Dask at all; nor with no items).

While no result comes in, the bar is redrawn every second (``bar.refresh()``); it is closed
(``bar.close()``) once every result is in. An exception raised by ``fn`` leaves this function
as it was raised (same type and message: ``distributed`` re-raises it from the worker), the
item gets no ``on_result``, the bar is not closed, and the items not yet done are cancelled
(the process pool this replaces ran them to their end first, then raised).
``fn`` and the items must pickle with ``cloudpickle``: what an importable module defines goes
by name (the workers import ``kite_gu``), what ``__main__`` defines (``python -m
kite_gu.apps.envelope``) by value.

:func:`sweep_session` keeps one cluster for several sweeps in a row (the optimizer's
generations, :mod:`kite_gu.optimize.search`).
"""

from __future__ import annotations

import contextlib
import functools
import logging
import os
import uuid
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from kite_gu.analysis.progress import Progress

#: seconds between two redraws of the bar while no result comes in
REFRESH = 1.0


def run_sweep(
    fn: Callable[[Any], Any],
    items: Sequence[Any],
    jobs: int,
    on_result: Callable[[int, Any], None],
    bar: Progress,
    scheduler: str | None = None,
) -> None:
    """``fn(item)`` for each of ``items``; see the module's doc for where and how."""
    if not items:
        _serial(fn, items, on_result, bar)
        return
    with sweep_session(jobs, scheduler, preload=_module_of(fn)) as run:
        run(fn, items, on_result, bar)


@contextlib.contextmanager
def sweep_session(
    jobs: int, scheduler: str | None = None, preload: Sequence[str] = ()
) -> Iterator[Callable[..., None]]:
    """One cluster for several sweeps in a row (an optimizer's generations): yields
    ``run(fn, items, on_result, bar)``, each call as :func:`run_sweep` on the same cluster (or
    in this process, in order, for ``jobs <= 1`` and no ``scheduler``). ``preload``: modules a
    local cluster's workers import before their first task (those of the functions to run)."""
    if scheduler is None and jobs <= 1:
        yield _serial
        return
    import distributed  # here: the serial path and importers of this module need no Dask

    with _client(distributed, jobs, scheduler, preload) as client, client.as_current():
        # as_current: distributed.wait below uses this client even if the caller has others
        yield functools.partial(_on_cluster, distributed, client)


def _serial(fn, items, on_result, bar) -> None:
    for i, item in enumerate(items):
        on_result(i, fn(item))
    bar.close()


def _on_cluster(distributed, client, fn, items, on_result, bar) -> None:
    tag = uuid.uuid4().hex[:8]
    # One callable per item (the item bound in a partial): Dask then passes it through as it
    # is, instead of looking into tuples/lists/dicts of arguments for tasks.
    futures = [
        client.submit(functools.partial(fn, item), key=f"sweep-{tag}-{i}", pure=False)
        for i, item in enumerate(items)
    ]
    index = {f.key: i for i, f in enumerate(futures)}
    pending = set(futures)
    try:
        while pending:
            try:
                finished, pending = distributed.wait(
                    pending, timeout=REFRESH, return_when="FIRST_COMPLETED"
                )
            except distributed.TimeoutError:
                bar.refresh()
                continue
            for fut in finished:
                on_result(index[fut.key], fut.result())
    except BaseException:
        client.cancel(list(pending))
        raise
    bar.close()


@contextlib.contextmanager
def _client(
    distributed: Any, jobs: int, scheduler: str | None, preload: Sequence[str] = ()
) -> Iterator[Any]:
    """A Client to ``scheduler``, or to a LocalCluster of ``jobs`` processes made for it
    (both closed on exit), its workers forked with ``preload`` imported (:func:`_forkserver`)."""
    if scheduler is not None:
        with distributed.Client(scheduler) as client:
            yield client
        return
    with (
        _forkserver(distributed, preload),
        distributed.LocalCluster(
            n_workers=jobs,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            # its HTTP server (health, metrics) stays, on a free port instead of 8787: no
            # "port 8787 is already in use" warning when another cluster runs here
            scheduler_kwargs={"dashboard_address": ":0"},
            silence_logs=logging.CRITICAL,
            # the environment of now (a forked worker would have the server's, from its start)
            env=dict(os.environ),
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        yield client


def _module_of(fn: Callable[..., Any]) -> tuple[str, ...]:
    """The module that defines ``fn`` (through ``functools.partial``), if a worker can import
    it by name (not ``__main__``)."""
    while isinstance(fn, functools.partial):
        fn = fn.func
    name = getattr(fn, "__module__", None)
    return (name,) if isinstance(name, str) and name != "__main__" else ()


@contextlib.contextmanager
def _forkserver(distributed: Any, preload: Sequence[str]) -> Iterator[None]:
    """While in it, a local cluster's workers are forked from a server process (Python's
    ``forkserver`` start method) instead of each being a new interpreter (``spawn``, Dask's
    default). The server, started with the first worker of this process, imported
    :mod:`kite_gu.analysis.sweep_worker` (Dask's worker, the closed loop and its compiled
    kernels) and ``preload`` once: a worker then starts with them in memory (about 4 s of
    CPU less each on this project's 2-core machine, docs/benchmarks.md) and computes the same.
    The server serves this process's later clusters as well; its preload list is the one of
    the first (a module it lacks is imported by the worker that needs it, as before)."""
    import multiprocessing

    import dask

    with dask.config.set({"distributed.worker.multiprocessing-method": "forkserver"}):
        # distributed sets its own preload list at its first use of the method: let it, then
        # set ours (read when the server starts; once it runs, a new list changes nothing)
        distributed.utils.get_mp_context()
        names = ["kite_gu.analysis.sweep_worker", *preload]
        multiprocessing.get_context("forkserver").set_forkserver_preload(names)
        yield
