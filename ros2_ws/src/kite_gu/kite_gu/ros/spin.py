"""The one spin and shutdown loop of every kite_gu process: a node's ``main()``, the container
(several nodes on one executor) and the replay (which plays the bag in the main thread).

- executor: ``rclpy.experimental.EventsExecutor`` (``KITE_EXECUTOR=single``: the
  SingleThreadedExecutor);
- spinning: ``spin_until_future_complete`` of a future never completed, with a finite
  timeout, in a loop until the context is shut down (SIGINT/SIGTERM) or a stop event is set
  (seen at the next timeout): the executor takes every event of that time in one call, where
  ``spin_once`` returned after each and the loop's own Python (``Context.ok()`` above all: 9 %
  of the recorder's busy thread under py-spy) ran once per message. ``EventsExecutor.spin()``
  (rclpy 7.1.6) waits without a timeout, then never fires timers nor sees the signals, and a
  ``spin()`` in another thread is not stopped by ``shutdown()``;
- shutdown, in the order that works: each node's ``close()`` if it has one (the recorder
  closes its bag), ``executor.shutdown()``, ``destroy_node()``, ``rclpy.try_shutdown()``.
"""

from __future__ import annotations

import faulthandler
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.task import Future


def make_executor():
    """EventsExecutor, or the SingleThreadedExecutor with ``KITE_EXECUTOR=single``."""
    if os.environ.get("KITE_EXECUTOR", "events") == "single":
        from rclpy.executors import SingleThreadedExecutor as Executor
    else:
        from rclpy.experimental import EventsExecutor as Executor
    return Executor()


SHUTDOWN_GRACE = 2.0
"""[s] wall time an error inside ``spin_once`` waits for a shutdown already on its way"""


def spin(executor, stop: threading.Event, timeout_sec: float = 1.0) -> None:
    """Spin until the default context is shut down or ``stop`` is set (looked at every
    ``timeout_sec`` of wall time); sets ``stop`` on the way out (so a main thread waiting on it
    wakes)."""
    context = rclpy.get_default_context()
    try:
        while not stop.is_set() and context.ok():
            # a future of its own per call: the executor may keep a done-callback on it
            executor.spin_until_future_complete(Future(), timeout_sec=timeout_sec)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # An error that the shutdown caused: a callback publishing when SIGINT/SIGTERM shut
        # the context down ("publisher's context is invalid"), or a message being converted
        # when SIGINT arrived (the KeyboardInterrupt turns into pybind11's "Unable to convert
        # call argument '0' to Python object" while rclpy's signal thread has not yet shut
        # the context down). The shutdown wins, the process ends cleanly; an error with no
        # shutdown following within SHUTDOWN_GRACE is the callback's own.
        if not _shutdown_follows(context, stop, SHUTDOWN_GRACE):
            raise
    finally:
        stop.set()


def _shutdown_follows(context, stop: threading.Event, grace: float) -> bool:
    """Whether the context is shut down (or ``stop`` set) now or within ``grace`` [s] of wall
    time. Polled: a shutdown by rclpy's signal handler runs no ``on_shutdown`` callback."""
    end = time.monotonic() + grace
    while context.ok() and not stop.is_set():
        if time.monotonic() >= end:
            return False
        time.sleep(0.01)
    return True


TEARDOWN_TIMEOUT = 3.0
"""[s] wall time the teardown after the nodes' ``close()`` (executor shutdown, destroy_node,
rclpy shutdown) may take before the process dumps every thread's stack to stderr and exits
with code 1"""


def close(executor, nodes: Sequence[Node], teardown_timeout: float | None = None) -> int:
    """Shut down in order: ``close()`` of each node that has one, the executor, the nodes,
    rclpy. 1 if a ``close()`` failed, else 0.

    The teardown after the closers is watched: about one graph run in thirty on 2026-12-23
    left a node process busy inside ``Node.destroy_node`` after SIGTERM until the launcher
    killed it 10 s later (docs/benchmarks.md). Everything the node owns is closed by then, so
    past ``teardown_timeout`` (default :data:`TEARDOWN_TIMEOUT`) the process ends itself:
    :func:`faulthandler.dump_traceback_later` (its own C thread, which needs no GIL) writes
    the stacks to the node's log, for the cause, and exits 1."""
    code = 0
    for node in nodes:
        closer = getattr(node, "close", None)
        if closer is None:
            continue
        try:
            closer()
        except Exception as exc:  # noqa: BLE001
            print(f"{node.get_name()}: error while closing: {exc!r}", file=sys.stderr)
            code = 1
    # faulthandler writes "Timeout (0:00:03)!" and every thread's stack, then _exit(1)
    limit = TEARDOWN_TIMEOUT if teardown_timeout is None else teardown_timeout
    faulthandler.dump_traceback_later(limit, exit=True, file=sys.stderr)
    try:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    finally:
        faulthandler.cancel_dump_traceback_later()
    return code


def run(
    factories: Sequence[Callable[[], Node]],
    args: list[str] | None = None,
    work: Callable[[list[Node], threading.Event], int] | None = None,
    timeout_sec: float = 1.0,
) -> int:
    """Init rclpy, build the nodes, spin them on one executor until SIGINT/SIGTERM, close.

    Without ``work`` the main thread spins. With ``work`` the executor spins in a thread and
    the main thread runs ``work(nodes, stop)``, whose return value is the exit code;
    ``stop`` is set when the context shuts down (SIGINT/SIGTERM) and ``work`` should return
    then. A node refusing its parameters (``SystemExit``) ends the process with its code
    (2), after the nodes built so far are destroyed.
    """
    rclpy.init(args=args)
    stop = threading.Event()
    rclpy.get_default_context().on_shutdown(stop.set)
    nodes: list[Node] = []
    try:
        for factory in factories:
            nodes.append(factory())
    except SystemExit as exc:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
        return int(exc.code or 0)
    except Exception:
        if rclpy.ok():
            raise
        return 0  # SIGINT/SIGTERM arrived while a node was being built
    executor = make_executor()
    for node in nodes:
        executor.add_node(node)
    code = 0
    try:
        if work is None:
            spin(executor, stop, timeout_sec)
        else:
            spinner = threading.Thread(
                target=spin, args=(executor, stop, timeout_sec), name="spin", daemon=True
            )
            spinner.start()
            try:
                code = work(nodes, stop)
            except KeyboardInterrupt:
                pass
            finally:
                stop.set()
                spinner.join(timeout=2.0)
    finally:
        code = close(executor, nodes) or code
    return code
