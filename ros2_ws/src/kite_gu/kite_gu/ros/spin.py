"""The one spin and shutdown loop of every kite_gu process: a node's ``main()``, the container
(several nodes on one executor) and the replay (which plays the bag in the main thread).

- executor: ``rclpy.experimental.EventsExecutor`` (``KITE_EXECUTOR=single``: the
  SingleThreadedExecutor);
- spinning: in a thread of its own, ``spin_until_future_complete`` of a future that only a stop
  completes, with a finite timeout, in a loop until the context is shut down or a stop event is
  set: the executor takes every event of that time in one call, where ``spin_once`` returned
  after each and the loop's own Python (``Context.ok()`` above all: 9 % of the recorder's busy
  thread under py-spy) ran once per message. ``EventsExecutor.spin()`` (rclpy 7.1.6) waits
  without a timeout, then never fires timers nor sees the signals, and a ``spin()`` in another
  thread is not stopped by ``shutdown()``;
- signals: SIGINT and SIGTERM are this module's, not rclpy's (``SignalHandlerOptions.NO``).
  A watcher thread learns of them (the wakeup fd), sets the stop and completes the spin's
  future, so the executor returns at once; the main thread waits on the stop or runs ``work``.
  The context is shut down only after the spinning has ended. rclpy's own handler shut the
  context down from its signal thread while the executor spun: when that fell inside the
  executor's first update of its entities, the update failed half done ("failed to initialize
  wait set: the given context is not valid"), the callbacks it had registered stayed behind
  and the executor's destructor aborted the process ("Destroying callback manager with
  callbacks remaining", exit -6; 4 of 720 SIGTERMs right after the start with four such
  processes on the two cores, 2026-12-24);
- shutdown, in the order that works: each node's ``close()`` if it has one (the recorder
  closes its bag), ``executor.shutdown()``, ``destroy_node()``, ``rclpy.try_shutdown()``.
"""

from __future__ import annotations

import faulthandler
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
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


class Stopper:
    """The stop of a spinning executor: :meth:`stop` sets the event and completes the future the
    executor spins on (:meth:`future` gives one per ``spin_until_future_complete``), so the
    executor returns at once instead of at its next timeout. From any thread."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self._future: Future | None = None

    def future(self) -> Future:
        """A new future for the next spin; done already if the stop came first."""
        self._future = Future()
        if self.event.is_set():
            self._future.set_result(None)
        return self._future

    def stop(self) -> None:
        if self.event.is_set():
            return
        self.event.set()
        future = self._future
        if future is not None and not future.done():
            future.set_result(None)


def spin(executor, stopper: Stopper, timeout_sec: float = 1.0) -> None:
    """Spin until the default context is shut down (looked at every ``timeout_sec`` of wall
    time) or ``stopper`` stops (at once); sets its event on the way out (so a main thread
    waiting on it wakes)."""
    event = stopper.event
    context = rclpy.get_default_context()
    try:
        while not event.is_set() and context.ok():
            # a future of its own per call: the executor may keep a done-callback on it
            executor.spin_until_future_complete(stopper.future(), timeout_sec=timeout_sec)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # An error that the shutdown caused: a callback publishing after another one shut the
        # context down ("publisher's context is invalid"), or an error while a stop is on its
        # way. The shutdown wins, the process ends cleanly; an error with no shutdown
        # following within SHUTDOWN_GRACE is the callback's own.
        if not _shutdown_follows(context, event, SHUTDOWN_GRACE):
            raise
    finally:
        event.set()


def _shutdown_follows(context, stop: threading.Event, grace: float) -> bool:
    """Whether the context is shut down (or ``stop`` set) now or within ``grace`` [s] of wall
    time. Polled: both can come from another thread (a node's ``rclpy.shutdown()``, the
    signal watcher)."""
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


class _Signals:
    """While in use (from the main thread), SIGINT and SIGTERM call ``stopper.stop()`` from a
    watcher thread; the handlers and wakeup fd before are restored after.

    Not from the Python handler itself: that runs in the main thread between two bytecodes,
    maybe while the main thread holds the very lock ``Event.set()`` takes (inside
    ``stop.wait()``), and would deadlock. The interpreter's C handler writes the signal's
    number to the wakeup fd (:func:`signal.set_wakeup_fd`); the watcher reads it there."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, stopper: Stopper) -> None:
        self.stopper = stopper
        self.old: dict = {}

    def __enter__(self) -> _Signals:
        self.read_fd, self.write_fd = os.pipe()
        os.set_blocking(self.write_fd, False)
        self.watcher = threading.Thread(target=self._watch, name="signals", daemon=True)
        self.watcher.start()
        self.old_fd = signal.set_wakeup_fd(self.write_fd, warn_on_full_buffer=False)
        for s in self.SIGNALS:
            self.old[s] = signal.signal(s, _noted)
        return self

    def _watch(self) -> None:
        numbers = {int(s) for s in self.SIGNALS}
        while data := os.read(self.read_fd, 64):  # b"" once the write end is closed
            if numbers.intersection(data):
                self.stopper.stop()
        os.close(self.read_fd)

    def __exit__(self, *exc) -> None:
        for s, handler in self.old.items():
            signal.signal(s, handler)
        signal.set_wakeup_fd(self.old_fd)
        os.close(self.write_fd)
        self.watcher.join(timeout=1.0)


def _noted(_signum, _frame) -> None:
    """The Python-level handler: nothing (the watcher of :class:`_Signals` acts)."""


def run(
    factories: Sequence[Callable[[], Node]],
    args: list[str] | None = None,
    work: Callable[[list[Node], threading.Event], int] | None = None,
    timeout_sec: float = 1.0,
) -> int:
    """Init rclpy, build the nodes, spin them on one executor until SIGINT/SIGTERM, close.

    The executor spins in a thread; the main thread waits, or runs ``work(nodes, stop)``, whose
    return value is the exit code. ``stop`` is set on SIGINT/SIGTERM and when the spinning ends
    (a node shut the context down, a callback failed); ``work`` should return then. A
    callback's error ends the process with its traceback (exit 1), after the shutdown. A node
    refusing its parameters (``SystemExit``) ends the process with its code (2), after the
    nodes built so far are destroyed. A signal while the nodes are built ends the process with
    exit 0 once they are.
    """
    stopper = Stopper()
    stop = stopper.event
    with _Signals(stopper):
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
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
        executor = make_executor()
        for node in nodes:
            executor.add_node(node)
        failure: list[BaseException] = []

        def spinner_main() -> None:
            try:
                spin(executor, stopper, timeout_sec)
            except BaseException as exc:  # noqa: BLE001 - raised again in the main thread
                failure.append(exc)

        code = 0
        spinner = threading.Thread(target=spinner_main, name="spin", daemon=True)
        spinner.start()
        try:
            if work is None:
                stop.wait()
            else:
                code = work(nodes, stop)
        finally:
            stopper.stop()
            spinner.join(timeout=2.0)
            code = close(executor, nodes) or code
        if failure:
            raise failure[0]
        return code
