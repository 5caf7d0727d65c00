"""kite_gu.ros.spin: the one spin and shutdown loop of the node processes, container and replay.

Each case runs a small process (``python -c``) on its own domain: timers fire while it spins,
SIGTERM ends it with exit 0 after the nodes' ``close()``, a ``work`` function's return value is
the exit code, and a node refusing its parameters ends it with that code.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest
from rosutil import isolated_env, new_domain

pytestmark = pytest.mark.integration

PROLOGUE = """
import sys, time
from rclpy.node import Node
from kite_gu.ros import spin

class N(Node):
    def __init__(self, name="spin_test"):
        super().__init__(name)
        self.create_timer(0.02, self.tick)
        self.ticks = 0
    def tick(self):
        self.ticks += 1
        if self.ticks == 3:
            print("ticking", flush=True)
    def close(self):
        print(f"closed {self.get_name()}", flush=True)
"""


def run_py(body: str, name: str, sigterm_after: str | None = None, timeout: float = 30.0):
    """Run ``PROLOGUE + body``; send SIGTERM once ``sigterm_after`` was printed. Returns
    (exit code, output)."""
    proc = subprocess.Popen(
        [sys.executable, "-c", PROLOGUE + body],
        env=isolated_env(new_domain()),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    out = []
    end = time.monotonic() + timeout
    try:
        if sigterm_after is not None:
            for line in proc.stdout:
                out.append(line)
                if sigterm_after in line:
                    proc.send_signal(signal.SIGTERM)
                    break
                if time.monotonic() > end:
                    break
        rest, _ = proc.communicate(timeout=max(1.0, end - time.monotonic()))
        out.append(rest)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode, "".join(out)


def test_nodes_spin_until_sigterm_then_close_in_order():
    code, out = run_py(
        "sys.exit(spin.run([N, lambda: N('spin_test_b')]))", "spin_a", sigterm_after="ticking"
    )
    assert code == 0, out
    assert "closed spin_test\n" in out and "closed spin_test_b\n" in out, out


def test_a_teardown_stuck_in_destroy_node_ends_the_process_after_its_timeout():
    """After the closers the teardown is watched: a destroy_node that never returns (as seen
    once in about thirty graph runs) ends the process with exit 1 and the stacks on stderr,
    instead of hanging until the launcher kills it."""
    body = """
spin.TEARDOWN_TIMEOUT = 0.5

class Stuck(N):
    def destroy_node(self):
        print("destroying", flush=True)
        while True:
            pass

sys.exit(spin.run([Stuck]))
"""
    t0 = time.monotonic()
    code, out = run_py(body, "spin_stuck", sigterm_after="ticking", timeout=20.0)
    assert code == 1, out
    assert "closed spin_test" in out and "destroying" in out, out  # the closer ran first
    assert "Timeout (0:00:00.500000)!" in out and "destroy_node" in out, out
    assert time.monotonic() - t0 < 15.0  # not the run_py timeout


def test_work_runs_in_the_main_thread_while_the_nodes_spin():
    body = """
def work(nodes, stop):
    t0 = time.monotonic()
    while nodes[0].ticks < 5 and time.monotonic() - t0 < 20:  # the spinner thread ticks
        stop.wait(0.01)
    return 3 if nodes[0].ticks >= 5 else 9
sys.exit(spin.run([N], work=work, timeout_sec=0.1))
"""
    code, out = run_py(body, "spin_b")
    assert code == 3, out
    assert "closed spin_test" in out, out


def test_work_is_stopped_by_sigterm():
    body = """
def work(nodes, stop):
    print("working", flush=True)
    stop.wait(20.0)
    return 0 if stop.is_set() else 9
sys.exit(spin.run([N], work=work, timeout_sec=0.1))
"""
    code, out = run_py(body, "spin_c", sigterm_after="working")
    assert code == 0, out


def test_a_sigterm_during_the_executors_first_update_ends_cleanly():
    """SIGTERM while the executor registers the node's entities, made certain: the first of
    the node's waitables (its publishers' event handlers) the executor adds to its wait set
    sends it, then waits 0.3 s. With rclpy's own signal handler the context was shut
    down meanwhile, the second waitable failed ("the given context is not valid"), the
    first one's callbacks stayed registered and the executor's destructor aborted the
    process ("Destroying callback manager with callbacks remaining", exit -6; seen in CI
    with a SIGTERM right after the start). The context now stays up until the spinning has
    ended: exit 0 after the node's close()."""
    body = """
import os, signal
class W(N):
    patched = fired = False
    @property
    def waitables(self):
        items = list(super().waitables)
        if not W.patched and len(items) >= 2:
            W.patched = True
            for w in items:  # the executor adds them in its own order: the first one fires
                def add_then_term(wait_set, add=w.add_to_wait_set):
                    add(wait_set)
                    if not W.fired:
                        W.fired = True
                        os.kill(os.getpid(), signal.SIGTERM)
                        time.sleep(0.3)
                w.add_to_wait_set = add_then_term
        return iter(items)
sys.exit(spin.run([lambda: W("spin_update")], timeout_sec=0.1))
"""
    code, out = run_py(body, "spin_h")
    assert code == 0, out
    assert "closed spin_update" in out and "callbacks remaining" not in out, out


def test_a_publish_cut_by_the_shutdown_ends_cleanly_but_other_errors_do_not():
    """A timer publishing while SIGTERM shuts the context down fails inside spin_once
    ("publisher's context is invalid"): the process still exits 0. The same publish made to
    fail with the context up is the callback's error and ends the process with it."""
    body = """
import rclpy
from std_msgs.msg import String
class P(N):
    def __init__(self):
        super().__init__("spin_pub")
        self.pub = self.create_publisher(String, "/spin_test", 1)
    def tick(self):
        if MODE == "shutdown":
            rclpy.shutdown()  # what the SIGTERM handler does, here inside the callback
        else:
            self.pub.destroy()  # publishing on it fails, the context up
        self.pub.publish(String(data="x"))
sys.exit(spin.run([P], timeout_sec=0.1))
"""
    code, out = run_py('MODE = "shutdown"\n' + body, "spin_e")
    assert code == 0, out
    code, out = run_py('MODE = "error"\n' + body, "spin_f")
    assert code != 0 and "Traceback" in out, out


def test_an_error_with_the_shutdown_on_its_way_ends_cleanly():
    """An error in a callback with a stop on its way ends cleanly: SIGINT while the executor
    converted a message made pybind11 report the pending KeyboardInterrupt as a RuntimeError
    (rclpy's own signal handler, before bef3afb). Emulated: the callback fails and SIGTERM
    follows 0.2 s later; the process exits 0 (the error is the shutdown's)."""
    body = """
import os, signal, threading, time
class P(N):
    def __init__(self):
        super().__init__("spin_late")
    def tick(self):
        kill = lambda: (time.sleep(0.2), os.kill(os.getpid(), signal.SIGTERM))
        threading.Thread(target=kill).start()
        raise RuntimeError("Unable to convert call argument '0' to Python object")
sys.exit(spin.run([P], timeout_sec=0.1))
"""
    code, out = run_py(body, "spin_g")
    assert code == 0, out


def test_a_refused_node_ends_the_process_with_its_code():
    body = """
def refuse():
    raise SystemExit(2)
sys.exit(spin.run([N, refuse]))
"""
    code, out = run_py(body, "spin_d")
    assert code == 2, out
    assert "closed" not in out  # built nodes are destroyed, not closed: nothing ran


def test_container_refuses_unknown_nodes():
    from kite_gu.apps import container

    assert container.main(["--nodes", "estimator_node,nope"]) == 2
    assert container.main([]) == 2


def test_container_spins_its_nodes_and_stops_on_sigterm():
    """Two nodes in one container process: both report on /diagnostics (1 Hz, so they are
    spun), SIGTERM ends the process with exit 0."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    domain = new_domain()
    proc = subprocess.Popen(
        [sys.executable, "-m", "kite_gu.apps.container", "--nodes", "controller_node,reeling_node"],
        env=isolated_env(domain),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node("spin_container_probe", context=ctx)
    seen: set[str] = set()
    node.create_subscription(
        DiagnosticArray, "/diagnostics", lambda m: seen.update(s.name for s in m.status), 10
    )
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    want = {"kite_gu/controller_node", "kite_gu/reeling_node"}
    try:
        end = time.monotonic() + 30.0
        while time.monotonic() < end and not want <= seen and proc.poll() is None:
            ex.spin_once(timeout_sec=0.1)
        assert want <= seen, (seen, proc.poll())
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=20.0)
        assert proc.returncode == 0, out
        assert "Traceback" not in out, out
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
