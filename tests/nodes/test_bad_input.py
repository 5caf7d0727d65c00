"""Bad input (issue 6): malformed messages on every subscribed topic, bad parameter values set
at run time through the parameter services, and bad parameter files at start, against the
installed estimator_node, controller_node, reeling_node and sim_node processes.

Each node under test runs as one process for the whole module (module-scoped fixture), on
its own ``ROS_DOMAIN_ID`` with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, so the nodes do not
see each other; this process hosts one driver node per domain (its own rclpy context, spun in
a thread). The driver publishes scripted inputs and waits on conditions with timeouts, never
on fixed sleeps.

What ``tests/nodes/test_nodes.py`` and ``tests/nodes/test_sim_node.py`` already cover is not
repeated: swapped line-angle names, a drum message with a short position array and a NaN azimuth
(estimator); a short estimate answered in the ``safe`` phase (controller); a drum message with
the wrong joint names (reeling); wrong steering name, NaN steering, too long / infinite /
missing main-drum effort (sim_node); a bad ``-p`` value at start for every node.

How an answer is matched to its input: each bad input is followed by a good one with a new
stamp; the node answers in order over one reliable writer, so the answers that arrived
before the good input's answer are all the answers the bad input got (none, one, or more).
The controller's and the reeling's answers to good inputs are compared with the ROS-free core
(``Supervisor``, ``Reeling``) fed the inputs the node should have taken: the good ones (and,
for the reeling, the non-finite ones, which the core holds by design), never the malformed
ones nor those with stamps going backwards or repeated.

Several checks in one test are collected and reported together (``Problems``), so one
failing behaviour does not hide the others of the same test.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import serialize_message
from rosutil import NodeProcess, isolated_env, new_domain
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from kite_gu.core import control as ctl
from kite_gu.core.params import load_params, replace_path, to_mapping
from kite_gu.core.reeling import Reeling
from kite_gu.ros import interface as itf
from kite_gu.ros.codecs import estimate_from_message
from kite_gu.ros.node_base import default_config_path

pytestmark = pytest.mark.integration

DT = 0.01  # control.rate = 100 Hz (config/system.yaml)
DT_NS = 10_000_000
NODES = ("estimator_node", "controller_node", "reeling_node", "sim_node")
_BASE = os.getpid() * 5
#: one domain per node under test, and one for the processes refused at start
DOMAINS: dict[str, int] = {}
"""each node's domain (and one for the refused start-ups), taken when the module's graph starts,
not at import: every pytest-xdist worker imports every module"""
SOURCE = "test_bad_input:1"  # header.frame_id of every command this module sends to sim_node
TORQUE = 20.0  # the drum torque this module commands (= control.reeling.torque_min)
WAIT = 20.0  # [s] timeout of a wait for an answer (a loaded machine)
DISCOVERY = 40.0  # [s] timeout of start-up and discovery
DIAG_WAIT = 4.0  # [s] timeout of a wait for /diagnostics to show something (1 Hz)
LEVELS = ("0", "1", "2", "3")  # DiagnosticStatus OK, WARN, ERROR, STALE

# drums dropout of sim_node (sim.faults): samples stamped 0.20 .. 0.25 s carry no drums
DROPOUT_START, DROPOUT_DURATION = 0.195, 0.06
DROPOUT_STEPS = range(20, 26)


# ---------------------------------------------------------------------------------- helpers
class Problems(list):
    """Checks collected over one test; ``done()`` fails with all of them."""

    def check(self, ok: bool, text: str) -> bool:
        if not ok:
            self.append(text)
        return ok

    def done(self) -> None:
        assert not self, "\n".join(self)


def _rejected(estimate: JointState) -> tuple[str, ...]:
    """The inputs an ``/estimator/estimate`` says were refused (its ``rejected`` bits)."""
    return itf.rejected_names(estimate.position[itf.ESTIMATE_NAMES.index("rejected")])


def js(t: float, names, position=(), velocity=(), effort=(), frame_id: str = "") -> JointState:
    return itf.joint_state(t, tuple(names), position, velocity, effort, frame_id=frame_id)


def truncated(msg: JointState, n: int = 30) -> bytes:
    """The first ``n`` bytes of a serialized message: the stamp is readable, the rest is not."""
    return serialize_message(msg)[:n]


def ns_of(msg) -> int:
    return itf.stamp_ns(msg.header.stamp)


def num(d: dict[str, str], key: str) -> float:
    try:
        return float(d.get(key, "0"))
    except ValueError:
        return math.nan


def rejections(d: dict[str, str]) -> float:
    """Sum of the node's counters whose key says 'reject'."""
    return sum(num(d, k) for k in d if "reject" in k and not k.startswith("_"))


def pv(value: Any, kind: int | None = None) -> ParameterValue:
    """A ParameterValue of the type of ``value`` (or of ``kind``)."""
    v = ParameterValue()
    if kind is None:
        if isinstance(value, bool):
            kind = ParameterType.PARAMETER_BOOL
        elif isinstance(value, int):
            kind = ParameterType.PARAMETER_INTEGER
        elif isinstance(value, float):
            kind = ParameterType.PARAMETER_DOUBLE
        elif isinstance(value, str):
            kind = ParameterType.PARAMETER_STRING
        else:
            kind = ParameterType.PARAMETER_DOUBLE_ARRAY
    v.type = kind
    if kind == ParameterType.PARAMETER_BOOL:
        v.bool_value = value
    elif kind == ParameterType.PARAMETER_INTEGER:
        v.integer_value = value
    elif kind == ParameterType.PARAMETER_DOUBLE:
        v.double_value = value
    elif kind == ParameterType.PARAMETER_STRING:
        v.string_value = value
    else:
        v.double_array_value = [float(x) for x in value]
    return v


def pv_python(v: ParameterValue) -> Any:
    t = v.type
    if t == ParameterType.PARAMETER_BOOL:
        return v.bool_value
    if t == ParameterType.PARAMETER_INTEGER:
        return v.integer_value
    if t == ParameterType.PARAMETER_DOUBLE:
        return v.double_value
    if t == ParameterType.PARAMETER_STRING:
        return v.string_value
    if t == ParameterType.PARAMETER_DOUBLE_ARRAY:
        return list(v.double_array_value)
    return ("type", t)


class Side:
    """The test's side of one node under test: a driver node in its own context on the node's
    domain, spun in a thread; records ``/diagnostics`` of the node and calls its parameter
    services."""

    def __init__(self, name: str, domain: int, setup: Callable[[Any], None]):
        self.name = name
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("bad_input_driver", context=self.ctx)
        self.diags: list[dict[str, str]] = []
        self.node.create_subscription(DiagnosticArray, itf.DIAGNOSTICS, self._on_diag, 50)
        self._set = self.node.create_client(SetParameters, f"/{name}/set_parameters")
        self._get = self.node.create_client(GetParameters, f"/{name}/get_parameters")
        setup(self.node)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        try:
            while self.ctx.ok():
                self.executor.spin_once(timeout_sec=0.1)
        except Exception:  # noqa: BLE001 - the context shut down from the main thread
            pass

    def close(self) -> None:
        self.ctx.try_shutdown()
        self.thread.join(timeout=5.0)
        self.executor.shutdown()
        self.node.destroy_node()

    # ------------------------------------------------------------------------ diagnostics
    def _on_diag(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name != f"kite_gu/{self.name}":
                continue
            d = {kv.key: kv.value for kv in st.values}
            level = st.level
            d["_level"] = str(ord(level) if isinstance(level, bytes) else int(level))
            d["_message"] = st.message
            d["_stamp"] = str(itf.from_time(msg.header.stamp))
            self.diags.append(d)

    def fresh_diag(
        self, cond: Callable[[dict[str, str]], bool] = lambda d: True, timeout: float = DIAG_WAIT
    ) -> dict[str, str]:
        """The newest /diagnostics of the node published after this call (its stamp, the
        node's wall clock) for which ``cond`` holds; after ``timeout`` the newest one after
        this call, whatever it says (the caller's checks then fail on it)."""
        t0 = time.time()

        def newest() -> dict[str, str] | None:
            for d in reversed(self.diags):
                if float(d["_stamp"]) > t0:
                    return d
            return None

        end = time.monotonic() + timeout
        while time.monotonic() < end:
            d = newest()
            if d is not None and cond(d):
                return d
            time.sleep(0.02)
        d = newest()
        if d is None:
            raise AssertionError(f"{self.name}: no /diagnostics for {timeout} s")
        return d

    # --------------------------------------------------------------------------- waiting
    @staticmethod
    def until(cond: Callable[[], bool], timeout: float = WAIT) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if cond():
                return True
            time.sleep(0.002)
        return cond()

    def wait(self, cond: Callable[[], bool], what: str, timeout: float = WAIT) -> None:
        if not self.until(cond, timeout):
            raise AssertionError(f"{self.name}: timed out after {timeout} s waiting for {what}")

    # ------------------------------------------------------------------------ parameters
    def _call(self, client, request):
        self.wait(lambda: client.service_is_ready(), f"service {client.srv_name}", DISCOVERY)
        fut = client.call_async(request)
        self.wait(fut.done, f"the answer of {client.srv_name}", 60.0)
        return fut.result()

    def set_param(self, name: str, value: ParameterValue):
        req = SetParameters.Request(parameters=[ParameterMsg(name=name, value=value)])
        res = self._call(self._set, req)
        assert len(res.results) == 1
        return res.results[0]

    def get_param(self, name: str) -> ParameterValue:
        res = self._call(self._get, GetParameters.Request(names=[name]))
        assert len(res.values) == 1
        return res.values[0]


# ------------------------------------------------------------------------ the four drivers
def _theta(t: float) -> float:
    return 0.5 + 0.05 * math.sin(t)


def _phi(t: float) -> float:
    return 0.1 * math.sin(t)


def _length(t: float) -> float:
    return 50.0 + t


class EstimatorSide(Side):
    def __init__(self, domain: int):
        self.est: list[JointState] = []

        def setup(n) -> None:
            n.create_subscription(JointState, itf.ESTIMATE, self.est.append, itf.STREAM_QOS)
            q = itf.STREAM_QOS
            self.pub_angles = n.create_publisher(JointState, itf.LINE_ANGLES, q)
            self.pub_drums = n.create_publisher(JointState, itf.DRUMS, q)
            self.pub_wind = n.create_publisher(Vector3Stamped, itf.WIND, q)
            self.pub_phase = n.create_publisher(String, itf.PHASE, itf.LATCHED_QOS)

        super().__init__("estimator_node", domain, setup)
        self.k = 0  # index of the last stamp used (t = k DT)
        self.last_wind_k = None
        self.warm = False

    def angles(self, k: int, phi=None, theta=None) -> JointState:
        t = k * DT
        phi = _phi(t) if phi is None else phi
        return js(t, itf.LINE_ANGLE_NAMES, [phi, _theta(t) if theta is None else theta])

    def drums(self, k: int, length=None, speed=1.0, force=300.0) -> JointState:
        t = k * DT
        r = _length(t) if length is None else length
        return js(t, itf.DRUM_NAMES, [r] * 3, [speed] * 3, [force, math.nan, math.nan])

    def wind(self, t: float, x: float = 5.0, y: float = 0.0) -> Vector3Stamped:
        w = Vector3Stamped()
        w.header.stamp = itf.to_time(t)
        w.header.frame_id = "gu"
        w.vector.x, w.vector.y = x, y
        return w

    def pair(self, k: int, wind: bool = False) -> None:
        if wind:
            self.pub_wind.publish(self.wind(k * DT))
            self.last_wind_k = k
        self.pub_angles.publish(self.angles(k))
        self.pub_drums.publish(self.drums(k))

    def answer(self, k: int, start: int = 0, timeout: float = WAIT) -> JointState:
        ns = k * DT_NS
        got: list[JointState] = []

        def found() -> bool:
            got[:] = [m for m in self.est[start:] if ns_of(m) == ns]
            return bool(got)

        self.wait(found, f"the estimate stamped {k * DT:.2f} s", timeout)
        return got[0]

    def ensure_warm(self) -> None:
        """Discovery both ways, then 30 good stamps with the anemometer every 10th."""
        if self.warm:
            return
        end = time.monotonic() + DISCOVERY
        while not self.est and time.monotonic() < end:
            self.pair(0)
            self.until(lambda: bool(self.est), 0.3)
        assert self.est, "estimator_node: no estimate for the probes"
        for k in range(1, 31):
            self.pair(k, wind=k % 10 == 0)
        e = dict(zip(itf.ESTIMATE_NAMES, self.answer(30).position, strict=True))
        assert e["valid"] == 1.0, e
        self.k = 30
        self.warm = True


def _estimate(t: float, vel: dict | None = None, **over) -> JointState:
    """A valid estimate of a wing in traction (all names, position/velocity/effort full)."""
    values = {n: math.nan for n in itf.ESTIMATE_NAMES}
    values.update(
        azimuth=0.1 * math.sin(3.0 * t),
        elevation=0.5,
        length=60.0,
        gamma=1.0,
        gamma_r=1.0,
        regularization_c=0.08,
        wind_direction=0.0,
        wind_direction_anemometer=0.0,
        wind_speed_anemometer=5.0,
        valid=1.0,
        traction_valid=0.0,
        angles_ok=1.0,
        drums_ok=1.0,
        load_cell_ok=1.0,
        anemometer_ok=1.0,
    )
    values.update(over)
    n = len(itf.ESTIMATE_NAMES)
    v = [0.3 * math.cos(3.0 * t), 0.1, 1.0] + [math.nan] * (n - 3)
    for i, key in enumerate(("azimuth", "elevation", "length")):
        if vel and key in vel:
            v[i] = vel[key]
    a = [0.0, 0.0, 0.0] + [math.nan] * (n - 3)
    return js(t, itf.ESTIMATE_NAMES, [values[k] for k in itf.ESTIMATE_NAMES], v, a)


class ControllerSide(Side):
    def __init__(self, domain: int, params):
        self.cmds: list[JointState] = []
        self.phases: list[str] = []

        def setup(n) -> None:
            n.create_subscription(JointState, itf.STEERING_CMD, self.cmds.append, itf.STREAM_QOS)
            n.create_subscription(
                String, itf.PHASE, lambda m: self.phases.append(m.data), itf.LATCHED_QOS
            )
            self.pub = n.create_publisher(JointState, itf.ESTIMATE, itf.STREAM_QOS)

        super().__init__("controller_node", domain, setup)
        self.ref = ctl.Supervisor(params)  # the core, fed what the node should take
        self.in_sync = True  # False after the node's answers left the reference
        self.k = 0
        self.marker = 0
        self.warm = False

    def _publish(self, msg) -> None:
        self.pub.publish(msg)

    def sync(self) -> None:
        """Send a malformed marker with a unique stamp, wait for its answer: everything sent
        before has been answered; then forget the answers so far."""
        self.marker += 1
        t = 1000.0 + self.marker
        ns = itf.stamp_ns(itf.to_time(t))
        end = time.monotonic() + DISCOVERY
        while time.monotonic() < end:
            self._publish(js(t, ("marker",), [0.0]))
            if self.until(lambda: any(ns_of(c) == ns for c in self.cmds), 0.3):
                self.cmds.clear()
                return
        raise AssertionError("controller_node: no answer to the marker estimates")

    def good(self, problems: Problems, what: str) -> JointState:
        """The next good estimate; its answer checked against the reference."""
        self.k += 1
        msg = _estimate(self.k * DT)
        n = len(self.cmds)
        self._publish(msg)
        ans = self.answer_to(msg, n)
        out = self.ref.update(itf.from_time(msg.header.stamp), estimate_from_message(msg))
        want = out.delta_ref if math.isfinite(out.delta_ref) else 0.0
        got = ans.position[0]
        problems.check(math.isfinite(got), f"{what}: a non-finite answer {got} to a good estimate")
        if self.in_sync and not got == pytest.approx(want, rel=1e-9, abs=1e-12):
            problems.append(
                f"{what}: the next good estimate (t = {self.k * DT:.2f} s) is answered with "
                f"{got!r}, the core fed the good inputs only gives {want!r} (mode {out.mode})"
            )
            self.in_sync = False
        return ans

    def answer_to(self, msg: JointState, start: int) -> JointState:
        ns = ns_of(msg)
        hit: list[JointState] = []

        def found() -> bool:
            hit[:] = [c for c in self.cmds[start:] if ns_of(c) == ns]
            return bool(hit)

        self.wait(found, f"the steering command stamped {ns * 1e-9:.2f} s")
        return hit[-1]

    def exchange(self, bad, problems: Problems, what: str) -> list[JointState]:
        """Send ``bad`` (a message or raw bytes), then a good estimate; the answers ``bad``
        got (the commands that arrived before the good one's)."""
        n = len(self.cmds)
        self._publish(bad)
        ans = self.good(problems, what)
        return self.cmds[n : self.cmds.index(ans, n)]

    def ensure_warm(self) -> None:
        if self.warm:
            return
        self.wait(
            lambda: self.pub.get_subscription_count() > 0, "the estimate subscriber", DISCOVERY
        )
        self.wait(lambda: "traction" in self.phases, "phase traction", DISCOVERY)
        self.sync()
        p = Problems()
        for _ in range(20):
            self.good(p, "warm-up")
        p.done()
        self.warm = True


class ReelingSide(Side):
    def __init__(self, domain: int, params):
        self.cmds: list[JointState] = []

        def setup(n) -> None:
            n.create_subscription(JointState, itf.MAIN_DRUM_CMD, self.cmds.append, itf.STREAM_QOS)
            self.pub = n.create_publisher(JointState, itf.DRUMS, itf.STREAM_QOS)
            self.pub_phase = n.create_publisher(String, itf.PHASE, itf.LATCHED_QOS)

        super().__init__("reeling_node", domain, setup)
        self.ref = Reeling(params)
        self.ref_phase = "traction"
        self.in_sync = True
        self.k = 0
        self.marker = 0
        self.warm = False
        self.last_torque = math.nan

    def drums(self, t: float, speed: float, force: float) -> JointState:
        return js(t, itf.DRUM_NAMES, [60.0] * 3, [speed] * 3, [force, math.nan, math.nan])

    def next_speed(self) -> float:
        """A measured speed near the reference's speed reference (the torque then is neither
        bounded nor zero, so it depends on the time step)."""
        if self.ref_phase == "traction":
            return 1.5 + 0.2 * math.sin(self.k * 0.3)
        s = self.ref.speed_ref
        return (s if s == s else 1.0) + 0.02

    def sync(self) -> None:
        self.marker += 1
        t = 1000.0 + self.marker
        ns = itf.stamp_ns(itf.to_time(t))
        end = time.monotonic() + DISCOVERY
        while time.monotonic() < end:
            self.pub.publish(js(t, ("marker",), [0.0], [0.0], [0.0]))
            if self.until(lambda: any(ns_of(c) == ns for c in self.cmds), 0.3):
                self.cmds.clear()
                return
        raise AssertionError("reeling_node: no answer to the marker drum messages")

    def answer_to(self, ns: int, start: int) -> JointState:
        hit: list[JointState] = []

        def found() -> bool:
            hit[:] = [c for c in self.cmds[start:] if ns_of(c) == ns]
            return bool(hit)

        self.wait(found, f"the drum command stamped {ns * 1e-9:.2f} s")
        return hit[-1]

    def feed(self, t: float, speed: float, force: float, problems: Problems, what: str):
        """A well-formed drum message (finite or not); its answer checked against the core."""
        msg = self.drums(t, speed, force)
        n = len(self.cmds)
        self.pub.publish(msg)
        ans = self.answer_to(ns_of(msg), n)
        want = self.ref.update(t, self.ref_phase, speed, force).torque
        got = ans.effort[0]
        problems.check(math.isfinite(got), f"{what}: a non-finite torque {got}")
        if self.in_sync and not got == pytest.approx(want, rel=1e-9, abs=1e-9):
            problems.append(
                f"{what}: answered with {got!r} N m at t = {t:.2f} s, the core fed the good "
                f"inputs only gives {want!r} N m"
            )
            self.in_sync = False
        self.last_torque = got
        return ans

    def good(self, problems: Problems, what: str):
        self.k += 1
        return self.feed(self.k * DT, self.next_speed(), 100.0, problems, what)

    def exchange(self, bad, problems: Problems, what: str) -> list[JointState]:
        n = len(self.cmds)
        self.pub.publish(bad)
        ans = self.good(problems, what)
        return self.cmds[n : self.cmds.index(ans, n)]

    def ensure_warm(self) -> None:
        if self.warm:
            return
        self.wait(lambda: self.pub.get_subscription_count() > 0, "the drums subscriber", DISCOVERY)
        self.sync()
        p = Problems()
        for _ in range(10):
            self.good(p, "warm-up")
        p.done()
        self.warm = True


class SimSide(Side):
    def __init__(self, domain: int):
        self.angles: list[JointState] = []
        self.drums: list[JointState] = []
        self.state: list[JointState] = []

        def setup(n) -> None:
            q = itf.STREAM_QOS
            n.create_subscription(JointState, itf.LINE_ANGLES, self.angles.append, q)
            n.create_subscription(JointState, itf.DRUMS, self.drums.append, q)
            n.create_subscription(JointState, itf.SIM_STATE, self.state.append, q)
            # publishers last: sim_node starts once it sees them
            self.pub_steer = n.create_publisher(JointState, itf.STEERING_CMD, q)
            self.pub_main = n.create_publisher(JointState, itf.MAIN_DRUM_CMD, q)

        super().__init__("sim_node", domain, setup)

    def pending(self) -> int:
        """Index of the step sim_node waits for (the newest line-angle sample)."""
        self.wait(lambda: bool(self.angles), "the first /gu/line_angles", DISCOVERY)
        return ns_of(self.angles[-1]) // DT_NS

    def steer(self, k: int, value: float = 0.0) -> JointState:
        return js(k * DT, itf.STEERING_NAMES, [value], frame_id=SOURCE)

    def main(self, k: int, value: float = TORQUE) -> JointState:
        return js(k * DT, itf.MAIN_DRUM_NAMES, (), (), [value], frame_id=SOURCE)

    def answer(self, k: int, steering: bool = True, main: bool = True) -> None:
        """Good commands for step ``k``; wait for step ``k + 1``."""
        if steering:
            self.pub_steer.publish(self.steer(k))
        if main:
            self.pub_main.publish(self.main(k))
        self.wait(lambda: self.pending() >= k + 1, f"step {k + 1} after the commands of step {k}")

    def advance_to(self, k: int) -> None:
        while (p := self.pending()) < k:
            self.answer(p, main=p not in DROPOUT_STEPS)

    def applied(self, k: int) -> tuple[float, float]:
        """(steering, motor torque) in /sim/state stamped ``k`` (the step ``k - 1 -> k``)."""
        ns = k * DT_NS
        self.wait(lambda: any(ns_of(m) == ns for m in self.state), f"/sim/state at step {k}")
        m = next(m for m in self.state if ns_of(m) == ns)
        i_s = itf.SIM_STATE_NAMES.index("steering")
        i_t = itf.SIM_STATE_NAMES.index("motor_torque")
        return m.position[i_s], m.position[i_t]


# ----------------------------------------------------------------------------------- fixture
BAD_CONFIGS = {
    # node: (what, file content or None for a file that does not exist, expected texts)
    "estimator_node": (
        "unknown key",
        "estimator:\n  angle_noise_std: 0.0035\n  bogus_key: 1.0\n",
        ("estimator.bogus_key", "unknown parameter"),
    ),
    "controller_node": (
        "wrong type",
        "control:\n  supervisor:\n    min_length: far\n",
        ("control.supervisor.min_length", "expected a number"),
    ),
    "reeling_node": ("file does not exist", None, ("cannot read parameter file",)),
    "sim_node": ("not YAML", "sim: {mode: lockstep\n", ("not valid YAML",)),
}


class Graph:
    def __init__(self, tmp: Path):
        self.tmp = tmp
        self.params = load_params(default_config_path())
        self.procs: dict[str, NodeProcess] = {}
        self.bad: dict[str, tuple[NodeProcess, Path]] = {}
        self.sides: dict[str, Side] = {}


@pytest.fixture(scope="module")
def graph(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bad_input")
    g = Graph(tmp)
    old = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    # sim_node: a parameter file with a drums dropout (a step that does not wait for the drum
    # command) and a deadline that never passes (steps advance only when answered)
    sim_cfg = to_mapping(g.params)
    sim_cfg["sim"]["lockstep_deadline"] = 3600.0
    sim_cfg["sim"]["faults"] = [
        {
            "kind": "dropout",
            "target": "drums",
            "start": DROPOUT_START,
            "duration": DROPOUT_DURATION,
            "value": 0.0,
        }
    ]
    sim_yaml = tmp / "sim.yaml"
    sim_yaml.write_text(yaml.safe_dump(sim_cfg))
    args = {
        # the estimator's wall-clock pairing timeout long enough that a loaded machine does not
        # split a stamp's two messages
        "estimator_node": ["-p", "estimator.sync_timeout_wall:=1.0"],
        # no wall-clock watchdog commands between the tests (they would carry old stamps)
        "controller_node": ["-p", "control.supervisor.input_timeout_wall:=3600.0"],
        "reeling_node": [],
        "sim_node": ["-p", f"config:={sim_yaml}"],
    }
    DOMAINS.update({n: new_domain() for n in (*NODES, "bad_config")})
    try:
        # the processes refused at start first: they run while the others start
        for name, (_, text, _) in BAD_CONFIGS.items():
            path = tmp / f"bad_{name}.yaml"
            if text is not None:
                path.write_text(text)
            env = isolated_env(DOMAINS["bad_config"])
            proc = NodeProcess(name, ["-p", f"config:={path}"], env, tmp / f"bad_{name}.log")
            g.bad[name] = (proc, path)
        ctl_params = replace_path(g.params, "control.supervisor.input_timeout_wall", 3600.0)
        g.sides["estimator_node"] = EstimatorSide(DOMAINS["estimator_node"])
        g.sides["controller_node"] = ControllerSide(DOMAINS["controller_node"], ctl_params)
        g.sides["reeling_node"] = ReelingSide(DOMAINS["reeling_node"], g.params)
        g.sides["sim_node"] = SimSide(DOMAINS["sim_node"])
        for name in NODES:
            env = isolated_env(DOMAINS[name])
            g.procs[name] = NodeProcess(name, args[name], env, tmp / f"{name}.log")
        yield g
    finally:
        for proc, _ in g.bad.values():
            proc.stop(signal.SIGKILL)
        for proc in g.procs.values():
            proc.stop()
        for side in g.sides.values():
            side.close()
        if old is None:
            os.environ.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
        else:
            os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = old


def _alive(g: Graph, name: str, problems: Problems) -> None:
    problems.check(
        g.procs[name].alive(),
        f"{name} is not running any more:\n{g.procs[name].output()[-3000:]}",
    )


# =========================================================================== estimator_node
def test_estimator_refuses_malformed_line_angles_and_drums(graph):
    h: EstimatorSide = graph.sides["estimator_node"]
    h.ensure_warm()
    p = Problems()
    base = h.fresh_diag()
    k = h.k + 1
    t = k * DT
    good_a, good_d = h.angles(k), h.drums(k)
    bad_angles = [
        js(t, itf.LINE_ANGLE_NAMES, [0.1]),  # position too short
        js(t, itf.LINE_ANGLE_NAMES, [0.1, 0.9, 0.2]),  # too long
        js(t, itf.LINE_ANGLE_NAMES, []),  # empty
        js(t, itf.LINE_ANGLE_NAMES, [0.1, 0.9], [1.0]),  # velocity of the wrong length
        js(t, (), [0.1, 0.9]),  # no names
        js(t, ("azimuth", "elevation", "roll"), [0.1, 0.9, 0.0]),  # an extra name
        truncated(good_a),  # not decodable
    ]
    bad_drums = [
        js(t, itf.DRUM_NAMES, [50.0] * 4, [1.0] * 3, [300.0] * 3),  # position too long
        js(t, itf.DRUM_NAMES, [50.0] * 3, [], [300.0] * 3),  # velocity empty
        js(t, itf.DRUM_NAMES, [50.0] * 3, [1.0] * 3, [300.0, 0.0]),  # effort of 2
        js(t, ("main", "left", "centre"), [50.0] * 3, [1.0] * 3),  # a wrong name
        js(t, (), [], [], []),  # empty
        truncated(good_d, 40),
    ]
    start = len(h.est)
    for m in bad_angles:
        h.pub_angles.publish(m)
    for m in bad_drums:
        h.pub_drums.publish(m)
    h.pair(k + 1)
    e = h.answer(k + 1, start)
    h.k = k + 1
    p.check(
        not [m for m in h.est[start:] if ns_of(m) == k * DT_NS],
        "an estimate was published for a stamp whose samples were all malformed",
    )
    pos = dict(zip(itf.ESTIMATE_NAMES, e.position, strict=True))
    p.check(
        pos["valid"] == 1.0 and not _rejected(e) and e.header.frame_id == "gu",
        f"next good stamp: {pos}, rejected {_rejected(e)!r}, frame {e.header.frame_id!r}",
    )
    p.check(abs(pos["elevation"] - _theta((k + 1) * DT)) < 0.01, f"elevation {pos['elevation']}")
    p.check(abs(pos["length"] - _length((k + 1) * DT)) < 0.05, f"length {pos['length']}")
    ka, kd = "rejected_line_angles", "rejected_drums"
    want_a, want_d = num(base, ka) + len(bad_angles), num(base, kd) + len(bad_drums)
    d = h.fresh_diag(lambda d: num(d, ka) >= want_a and num(d, kd) >= want_d)
    p.check(num(d, ka) == want_a, f"/diagnostics {ka!r} = {d.get(ka)}, want {want_a:g}")
    p.check(num(d, kd) == want_d, f"/diagnostics {kd!r} = {d.get(kd)}, want {want_d:g}")
    _alive(graph, "estimator_node", p)
    p.done()


def test_estimator_rejects_non_finite_samples_and_goes_on(graph):
    h: EstimatorSide = graph.sides["estimator_node"]
    h.ensure_warm()
    p = Problems()
    base = h.fresh_diag()
    k0 = h.k
    # the anemometer samples first, and only then the stamps that fuse them (the wind topic is
    # not ordered with the others): the node counts each sample it receives ("wind")
    w_nan, w_inf = k0 + 6, k0 + 7
    h.pub_wind.publish(h.wind(w_nan * DT, x=math.nan))
    h.pub_wind.publish(h.wind(w_inf * DT, x=math.inf, y=math.inf))
    h.fresh_diag(lambda d: num(d, "wind") >= num(base, "wind") + 2)
    cases = {
        k0 + 1: ("angles", h.angles(k0 + 1, phi=math.inf), h.drums(k0 + 1)),
        k0 + 2: ("angles", h.angles(k0 + 2, theta=-math.inf), h.drums(k0 + 2)),
        k0 + 3: ("drums", h.angles(k0 + 3), h.drums(k0 + 3, length=math.inf)),
        k0 + 4: ("drums", h.angles(k0 + 4), h.drums(k0 + 4, speed=math.nan)),
        k0 + 5: ("load_cell", h.angles(k0 + 5), h.drums(k0 + 5, force=-math.inf)),
        w_nan: ("anemometer", h.angles(w_nan), h.drums(w_nan)),
        w_inf: ("anemometer", h.angles(w_inf), h.drums(w_inf)),
    }
    start = len(h.est)
    for _, a, dr in cases.values():
        h.pub_angles.publish(a)
        h.pub_drums.publish(dr)
    for k in range(k0 + 8, k0 + 11):
        h.pair(k)
    h.answer(k0 + 10, start)
    h.k = k0 + 10
    new = {ns_of(m): m for m in h.est[start:]}
    for k, (what, _, _) in cases.items():
        m = new.get(k * DT_NS)
        if not p.check(m is not None, f"no estimate for the stamp with a non-finite {what}"):
            continue
        p.check(what in _rejected(m), f"{what}: rejected {_rejected(m)!r}")
    for m in new.values():
        v = list(m.position[:3]) + list(m.velocity[:3])
        p.check(all(math.isfinite(x) for x in v), f"a non-finite estimate {v}")
    last = dict(zip(itf.ESTIMATE_NAMES, new[(k0 + 10) * DT_NS].position, strict=True))
    p.check(last["valid"] == 1.0, f"not valid again after the bad samples: {last}")
    p.check(not _rejected(new[(k0 + 10) * DT_NS]), "good samples flagged as rejected")
    p.check(abs(last["elevation"] - _theta((k0 + 10) * DT)) < 0.01, f"{last['elevation']}")
    want = {"angles": 2, "drums": 2, "load_cell": 1, "anemometer": 2}

    def counted(d):
        return all(
            num(d, f"core_rejected_{n}") >= num(base, f"core_rejected_{n}") + c
            for n, c in want.items()
        )

    d = h.fresh_diag(counted)
    for n, c in want.items():
        key = f"core_rejected_{n}"
        p.check(num(d, key) == num(base, key) + c, f"{key!r} = {d.get(key)}, want +{c}")
    _alive(graph, "estimator_node", p)
    p.done()


def test_estimator_drops_samples_with_stamps_backwards_or_repeated(graph):
    h: EstimatorSide = graph.sides["estimator_node"]
    h.ensure_warm()
    p = Problems()
    base = h.fresh_diag()
    k0 = h.k  # estimated already
    start = len(h.est)
    # repeated stamp and a stamp 5 periods back, with values far off (elevation 1.2, 80 m)
    for k in (k0, k0 - 5):
        h.pub_angles.publish(h.angles(k, theta=1.2))
        h.pub_drums.publish(h.drums(k, length=80.0))
    h.pair(k0 + 1)
    e = h.answer(k0 + 1, start)
    p.check(
        [ns_of(m) for m in h.est[start:]] == [(k0 + 1) * DT_NS],
        f"estimates for old stamps: {[ns_of(m) * 1e-9 for m in h.est[start:]]}",
    )
    pos = dict(zip(itf.ESTIMATE_NAMES, e.position, strict=True))
    p.check(
        abs(pos["elevation"] - _theta((k0 + 1) * DT)) < 0.01,
        f"elevation {pos['elevation']} moved by a late sample",
    )
    p.check(abs(pos["length"] - _length((k0 + 1) * DT)) < 0.05, f"length {pos['length']}")
    d = h.fresh_diag(lambda d: num(d, "late_samples") >= num(base, "late_samples") + 4)
    p.check(
        num(d, "late_samples") >= num(base, "late_samples") + 4,
        f"late_samples {base.get('late_samples')} -> {d.get('late_samples')} for 4 messages",
    )
    # the anemometer: a sample older than the last one taken, then one with the same stamp
    # (wind from 1 rad: it must not turn the wind direction)
    key = "core_rejected_anemometer"
    for i, t_w in enumerate(((h.last_wind_k - 5) * DT, h.last_wind_k * DT)):
        n_wind = num(base, "wind") + i
        h.pub_wind.publish(h.wind(t_w, x=5.0 * math.cos(1.0), y=5.0 * math.sin(1.0)))
        h.fresh_diag(lambda d, n=n_wind: num(d, "wind") >= n + 1)
        k = k0 + 2 + i
        s = len(h.est)
        h.pair(k)
        m = h.answer(k, s)
        what = ("a stamp going backwards", "a repeated stamp")[i]
        p.check(
            "anemometer" in _rejected(m),
            f"anemometer sample with {what}: rejected {_rejected(m)!r}",
        )
        wd = dict(zip(itf.ESTIMATE_NAMES, m.position, strict=True))["wind_direction"]
        p.check(abs(wd) < 0.05, f"anemometer sample with {what} moved the wind to {wd} rad")
    h.k = k0 + 3
    d = h.fresh_diag(lambda d: num(d, key) >= num(base, key) + 2)
    p.check(num(d, key) == num(base, key) + 2, f"{key!r} {base.get(key)} -> {d.get(key)}")
    _alive(graph, "estimator_node", p)
    p.done()


def test_estimator_refuses_unknown_phases(graph):
    h: EstimatorSide = graph.sides["estimator_node"]
    h.ensure_warm()
    p = Problems()
    base = h.fresh_diag()

    def phase_rejections(d):
        return sum(num(d, k) for k in d if "reject" in k and "phase" in k)

    # one at a time: the phase topic keeps the last message only (depth 1)
    for i, s in enumerate(("bogus", "", "Traction")):
        h.pub_phase.publish(String(data=s))
        want = phase_rejections(base) + i + 1
        d = h.fresh_diag(lambda d, want=want: phase_rejections(d) >= want)
        if not p.check(
            phase_rejections(d) == want,
            f"unknown phase {s!r} is not counted as rejected on /diagnostics "
            f"(keys: {sorted(k for k in d if not k.startswith('_'))})",
        ):
            break
    h.pub_phase.publish(String(data="traction"))
    h.k += 1
    s = len(h.est)
    h.pair(h.k)
    e = dict(zip(itf.ESTIMATE_NAMES, h.answer(h.k, s).position, strict=True))
    p.check(e["valid"] == 1.0, f"estimate after the phases: {e}")
    _alive(graph, "estimator_node", p)
    p.done()


# ========================================================================== controller_node
def _neutral_answer(answers: list[JointState], bad_ns: int, what: str, p: Problems) -> None:
    """``answers`` must be exactly one neutral steering command stamped ``bad_ns``."""
    if not p.check(len(answers) == 1, f"{what}: {len(answers)} answers (want 1)"):
        return
    a = answers[0]
    p.check(ns_of(a) == bad_ns, f"{what}: answered with stamp {ns_of(a)}, want {bad_ns}")
    p.check(list(a.name) == ["steering"] and len(a.position) == 1, f"{what}: {a}")
    p.check(a.position[0] == 0.0, f"{what}: answered with {a.position[0]!r}, want neutral 0.0")


def test_controller_answers_malformed_estimates_with_neutral_steering(graph):
    """In traction (test_nodes.py only tried it in the safe phase, where 0.0 is the answer
    anyway): every malformed estimate is answered once, with 0.0, with its stamp."""
    h: ControllerSide = graph.sides["controller_node"]
    h.ensure_warm()
    p = Problems()
    base = h.fresh_diag()
    n = len(itf.ESTIMATE_NAMES)

    def bad(**kw) -> JointState:
        m = _estimate((h.k + 1) * DT)
        for key, value in kw.items():
            setattr(m, key, value)
        return m

    names = list(itf.ESTIMATE_NAMES)
    swapped = names[:]
    swapped[0], swapped[1] = swapped[1], swapped[0]
    m0 = _estimate(0.0)
    cases = {
        "swapped names": lambda: bad(name=swapped),
        "a name missing": lambda: bad(
            name=names[:-1],
            position=list(m0.position[:-1]),
            velocity=list(m0.velocity[:-1]),
            effort=list(m0.effort[:-1]),
        ),
        "position too short": lambda: bad(position=list(m0.position[:3])),
        "position too long": lambda: bad(position=list(m0.position) + [0.0]),
        "velocity empty": lambda: bad(velocity=[]),
        "effort too short": lambda: bad(effort=[0.0] * 3),
        "no names, no values": lambda: bad(name=[], position=[], velocity=[], effort=[]),
        "not decodable": lambda: truncated(_estimate((h.k + 1) * DT)),
    }
    assert n == len(names)
    for what, make in cases.items():
        msg = make()
        bad_ns = (h.k + 1) * DT_NS
        h.k += 1  # the bad message takes a stamp of its own
        _neutral_answer(h.exchange(msg, p, what), bad_ns, what, p)
    p.check(h.phases[-1] == "traction", f"phases {h.phases}")
    key = "rejected_estimates"
    d = h.fresh_diag(lambda d: num(d, key) >= num(base, key) + len(cases))
    p.check(num(d, key) == num(base, key) + len(cases), f"{key!r} {base.get(key)} -> {d.get(key)}")
    _alive(graph, "controller_node", p)
    p.done()


def test_controller_answers_nan_estimates_neutral_and_reports_them(graph):
    h: ControllerSide = graph.sides["controller_node"]
    h.ensure_warm()
    p = Problems()
    base = h.fresh_diag()
    cases = {
        "NaN elevation": {"elevation": math.nan},
        "NaN azimuth": {"azimuth": math.nan},
        "NaN length": {"length": math.nan},
        "NaN wind direction": {"wind_direction": math.nan},
        "NaN elevation rate": {"vel": {"elevation": math.nan}},
    }
    for what, over in cases.items():
        h.k += 1
        msg = _estimate(h.k * DT, **over)
        _neutral_answer(h.exchange(msg, p, what), ns_of(msg), what, p)
    p.check(h.phases[-1] == "traction", f"phases {h.phases}")
    d = h.fresh_diag(lambda d: rejections(d) >= rejections(base) + len(cases))
    p.check(
        rejections(d) == rejections(base) + len(cases),
        f"{len(cases)} estimates with NaN in what the controller steers by are not counted on "
        f"/diagnostics: { ({k: v for k, v in d.items() if not k.startswith('_')}) }",
    )
    _alive(graph, "controller_node", p)
    p.done()


def test_controller_answers_estimates_with_stamps_backwards_or_repeated_neutral(graph):
    h: ControllerSide = graph.sides["controller_node"]
    h.ensure_warm()
    p = Problems()
    base = h.fresh_diag()
    cases = {
        "repeated stamp": h.k,  # the stamp of the last good estimate, answered already
        "stamp 10 periods back": h.k - 10,
    }
    for what, k in cases.items():
        msg = _estimate(k * DT, azimuth=0.4)  # a different wing position
        _neutral_answer(h.exchange(msg, p, what), ns_of(msg), what, p)
    d = h.fresh_diag(lambda d: rejections(d) >= rejections(base) + len(cases))
    p.check(
        rejections(d) == rejections(base) + len(cases),
        f"estimates with stamps going backwards / repeated are not counted on /diagnostics: "
        f"{ ({k: v for k, v in d.items() if not k.startswith('_')}) }",
    )
    _alive(graph, "controller_node", p)
    p.done()


def test_controller_answers_infinite_estimates_neutral_and_stays_in_its_phase(graph):
    """Last of the controller's input tests: an infinite line length in a valid estimate
    would end the traction phase."""
    h: ControllerSide = graph.sides["controller_node"]
    h.ensure_warm()
    p = Problems()
    base = h.fresh_diag()
    n_phases = len(h.phases)
    cases = {
        "+inf elevation": {"elevation": math.inf},
        "-inf elevation": {"elevation": -math.inf},
        "-inf azimuth": {"azimuth": -math.inf},
        "+inf gamma": {"gamma": math.inf},
        "+inf azimuth rate": {"vel": {"azimuth": math.inf}},
        "+inf length": {"length": math.inf},
    }
    for what, over in cases.items():
        h.k += 1
        msg = _estimate(h.k * DT, **over)
        _neutral_answer(h.exchange(msg, p, what), ns_of(msg), what, p)
    p.check(
        h.phases[n_phases:] == [],
        f"infinite estimates changed the phase: {h.phases[n_phases:]} (traction before)",
    )
    d = h.fresh_diag(lambda d: rejections(d) >= rejections(base) + len(cases))
    p.check(
        rejections(d) == rejections(base) + len(cases),
        f"infinite estimates are not counted as rejected on /diagnostics: "
        f"{ ({k: v for k, v in d.items() if not k.startswith('_')}) }",
    )
    p.check(
        num(d, "callback_errors") == num(base, "callback_errors"),
        f"callback errors: {base.get('callback_errors')} -> {d.get('callback_errors')}; "
        f"level {d['_level']}, {d['_message']!r}",
    )
    _alive(graph, "controller_node", p)
    p.done()


# ============================================================================= reeling_node
def _held(answers: list[JointState], bad_ns: int, last: float, what: str, p: Problems) -> None:
    if not p.check(len(answers) == 1, f"{what}: {len(answers)} answers (want 1)"):
        return
    a = answers[0]
    p.check(ns_of(a) == bad_ns, f"{what}: answered with stamp {ns_of(a)}, want {bad_ns}")
    p.check(list(a.name) == ["main"] and len(a.effort) == 1, f"{what}: {a}")
    p.check(a.effort[0] == last, f"{what}: answered {a.effort[0]!r} N m, the last was {last!r}")


def test_reeling_answers_malformed_drums_with_the_last_torque(graph):
    h: ReelingSide = graph.sides["reeling_node"]
    h.ensure_warm()
    p = Problems()
    base = h.fresh_diag()
    names = itf.DRUM_NAMES
    cases = {
        "position too short": lambda t: js(t, names, [60.0] * 2, [1.0] * 3, [100.0] * 3),
        "velocity too long": lambda t: js(t, names, [60.0] * 3, [1.0] * 4, [100.0] * 3),
        "effort empty": lambda t: js(t, names, [60.0] * 3, [1.0] * 3, []),
        "a wrong name": lambda t: js(
            t, ("main", "left", "centre"), [60.0] * 3, [1.0] * 3, [100.0] * 3
        ),
        "no names": lambda t: js(t, (), [60.0] * 3, [1.0] * 3, [100.0] * 3),
        "not decodable": lambda t: truncated(h.drums(t, 1.0, 100.0)),
    }
    for what, make in cases.items():
        h.k += 1  # the bad message takes a stamp of its own
        last, bad_ns = h.last_torque, h.k * DT_NS
        _held(h.exchange(make(h.k * DT), p, what), bad_ns, last, what, p)
    key = "rejected_drums"
    d = h.fresh_diag(lambda d: num(d, key) >= num(base, key) + len(cases))
    p.check(num(d, key) == num(base, key) + len(cases), f"{key!r} {base.get(key)} -> {d.get(key)}")
    _alive(graph, "reeling_node", p)
    p.done()


def test_reeling_holds_the_last_torque_on_non_finite_drums(graph):
    h: ReelingSide = graph.sides["reeling_node"]
    h.ensure_warm()
    p = Problems()
    base = h.fresh_diag()
    cases = [
        ("NaN speed", math.nan, 100.0),
        ("+inf speed", math.inf, 100.0),
        ("-inf force", 1.5, -math.inf),
        ("NaN force", 1.5, math.nan),
    ]
    for what, speed, force in cases:
        h.k += 1
        last = h.last_torque
        n = len(h.cmds)
        # well-formed: the node hands it to the core, which holds the last torque
        h.feed(h.k * DT, speed, force, p, what)
        _held(h.cmds[n:], h.k * DT_NS, last, what, p)
    # visible on /diagnostics: a rejection counter, or (while the hold is the latest output)
    # the reeling mode hold_last
    d = h.fresh_diag()
    p.check(
        rejections(d) >= rejections(base) + len(cases) or d.get("mode") == "hold_last",
        f"non-finite drum samples are not visible on /diagnostics: {d}",
    )
    h.good(p, "good drums after the non-finite ones")
    _alive(graph, "reeling_node", p)
    p.done()


def test_reeling_refuses_drums_with_stamps_backwards_or_repeated(graph):
    """In retraction, where the speed reference ramps with the time step: a sample from the
    past must not move the reeling's clock back."""
    h: ReelingSide = graph.sides["reeling_node"]
    h.ensure_warm()
    p = Problems()
    h.pub_phase.publish(String(data="retraction"))
    h.fresh_diag(lambda d: d.get("phase") == "retraction")
    h.ref_phase = "retraction"
    for _ in range(5):
        h.good(p, "retraction")
    base = h.fresh_diag()
    cases = {"repeated stamp": h.k, "stamp 5 periods back": h.k - 5}
    for what, k in cases.items():
        last = h.last_torque
        msg = h.drums(k * DT, h.ref.speed_ref - 1.0, 400.0)  # would pull hard
        _held(h.exchange(msg, p, what), k * DT_NS, last, what, p)
    for _ in range(3):
        h.good(p, "retraction after the old stamps")
    d = h.fresh_diag(lambda d: rejections(d) >= rejections(base) + len(cases))
    p.check(
        rejections(d) == rejections(base) + len(cases),
        f"drum samples with stamps backwards / repeated are not counted on /diagnostics: {d}",
    )
    _alive(graph, "reeling_node", p)
    p.done()


def test_reeling_refuses_unknown_phases(graph):
    h: ReelingSide = graph.sides["reeling_node"]
    h.ensure_warm()
    p = Problems()
    base = h.fresh_diag()
    phase = base.get("phase")
    key = "rejected_phases"
    # one at a time: the phase topic keeps the last message only (depth 1)
    for i, s in enumerate(("bogus", "", "Traction", "retraction ")):
        h.pub_phase.publish(String(data=s))
        want = num(base, key) + i + 1
        d = h.fresh_diag(lambda d, want=want: num(d, key) >= want)
        if not p.check(num(d, key) == want, f"{s!r}: {key!r} = {d.get(key)}, want {want:g}"):
            break
        p.check(d.get("phase") == phase, f"{s!r}: phase {phase!r} -> {d.get('phase')!r}")
    for _ in range(3):
        h.good(p, f"drums after unknown phases (phase {phase})")
    _alive(graph, "reeling_node", p)
    p.done()


# ================================================================================= sim_node
def test_sim_node_refuses_malformed_commands_not_covered_elsewhere(graph):
    h: SimSide = graph.sides["sim_node"]
    p = Problems()
    k = h.pending()
    assert k < 15, f"sim_node is at step {k} already"
    base = h.fresh_diag()
    bad_steer = [
        js(k * DT, itf.STEERING_NAMES, [], frame_id=SOURCE),  # position empty
        js(k * DT, itf.STEERING_NAMES, [0.3, 0.3], frame_id=SOURCE),  # too long
        js(k * DT, (), [0.3], frame_id=SOURCE),  # no names
        js(k * DT, ("steering", "left"), [0.3, 0.3], frame_id=SOURCE),  # an extra name
        js(k * DT, itf.STEERING_NAMES, [-math.inf], frame_id=SOURCE),
        js(k * DT, itf.STEERING_NAMES, [0.3], [math.nan], frame_id=SOURCE),  # NaN velocity
        truncated(h.steer(k, 0.3)),
    ]
    bad_main = [
        js(k * DT, ("left",), (), (), [77.0], frame_id=SOURCE),  # wrong name
        js(k * DT, itf.MAIN_DRUM_NAMES, [1.0, 2.0], (), [77.0], frame_id=SOURCE),  # position 2
        js(k * DT, itf.MAIN_DRUM_NAMES, (), (), [-math.inf], frame_id=SOURCE),
        js(k * DT, (), (), (), [], frame_id=SOURCE),  # empty
        truncated(h.main(k, 77.0), 36),
    ]
    for m in bad_steer:
        h.pub_steer.publish(m)
    for m in bad_main:
        h.pub_main.publish(m)
    h.answer(k)  # the good commands of step k: the step goes on with them
    h.answer(k + 1)
    for j in (k + 1, k + 2):
        steering, torque = h.applied(j)
        p.check(steering == 0.0 and torque == TORQUE, f"step {j}: applied {steering}, {torque}")
    keys = {
        "rejected_steering_cmd": len(bad_steer),
        "rejected_main_drum_cmd": len(bad_main),
        "rejected_commands": len(bad_steer) + len(bad_main),
    }
    d = h.fresh_diag(lambda d: all(num(d, key) >= num(base, key) + n for key, n in keys.items()))
    for key, n in keys.items():
        p.check(num(d, key) == num(base, key) + n, f"{key!r} {base.get(key)} -> {d.get(key)}")
    p.check(d["missed_deadlines"] == base["missed_deadlines"], "missed deadlines")
    _alive(graph, "sim_node", p)
    p.done()


def test_sim_node_never_applies_commands_with_stamps_backwards_or_repeated(graph):
    """Steps 20-25 have no drum sample (an injected drums dropout): sim_node does not wait for
    the drum command there and applies the last one it received. A command with a repeated
    or an older stamp must not become that command, and must be visible on /diagnostics."""
    h: SimSide = graph.sides["sim_node"]
    p = Problems()
    assert h.pending() <= 17, f"sim_node is at step {h.pending()} already"
    h.advance_to(17)
    base = h.fresh_diag()
    # step 17: a second steering command for the same step, after the first
    h.pub_steer.publish(h.steer(17, 0.0))
    h.pub_steer.publish(h.steer(17, 0.3))
    h.pub_main.publish(h.main(17))
    h.wait(lambda: h.pending() >= 18, "step 18")
    h.answer(18)
    h.answer(19)  # step 20 has no drums: it will not wait for a drum command
    assert h.pending() == 20
    # step 20: drum commands of step 19 again and of step 18, a steering command of step 18
    h.pub_main.publish(h.main(19, 77.0))
    h.pub_main.publish(h.main(18, 88.0))
    h.pub_steer.publish(h.steer(18, 0.4))
    # then a malformed drum command (counted): once it is counted the two before it are in
    rej = num(base, "rejected_main_drum_cmd")
    h.pub_main.publish(js(0.0, ("marker",), (), (), [1.0], frame_id=SOURCE))
    h.fresh_diag(lambda d: num(d, "rejected_main_drum_cmd") >= rej + 1)
    for k in DROPOUT_STEPS:  # steering only
        h.answer(k, main=False)
    h.answer(26)
    h.answer(27)
    for k in range(18, 29):
        steering, torque = h.applied(k)
        p.check(
            torque == TORQUE,
            f"step {k - 1} -> {k}: torque {torque} N m applied, the last "
            f"drum command in stamp order was {TORQUE}",
        )
        p.check(steering == 0.0, f"step {k - 1} -> {k}: steering {steering} m applied")
    visible = ("late_commands", "rejected_commands", "ignored_commands", "stale_commands")

    def total(d):
        return sum(num(d, key) for key in visible)

    want = total(base) + 4 + 1  # the four old / repeated commands, the marker
    d = h.fresh_diag(lambda d: total(d) >= want)
    p.check(
        total(d) == want,
        f"4 commands with repeated or old stamps: "
        f"{ {k: (base.get(k), d.get(k)) for k in visible} } (want +4, +1 marker)",
    )
    p.check(d["missed_deadlines"] == base["missed_deadlines"], "missed deadlines")
    _alive(graph, "sim_node", p)
    p.done()


# =============================================================================== parameters
BAD_PARAMS = [
    # node, parameter, value, what is wrong
    ("estimator_node", "estimator.shear_exponent", pv(1.5), "above the descriptor's range"),
    ("estimator_node", "estimator.angle_noise_std", pv(-1.0), "out of range"),
    ("estimator_node", "estimator.drum_timeout", pv(math.nan), "NaN"),
    ("estimator_node", "estimator.angle_noise_std", pv("small"), "wrong type (text)"),
    ("estimator_node", "estimator.traction_min_samples", pv(2.5), "wrong type (float for int)"),
    ("estimator_node", "estimator.direction_source", pv("compass"), "unknown choice"),
    ("estimator_node", "config", pv("/tmp/other.yaml"), "config at run time"),
    ("controller_node", "control.supervisor.min_elevation", pv(2.0), "above the range"),
    ("controller_node", "control.retraction.k_theta", pv(2.5), "out of range (open bound)"),
    ("controller_node", "control.supervisor.estimate_timeout", pv(math.inf), "infinite"),
    ("controller_node", "control.supervisor.min_length", pv("far"), "wrong type (text)"),
    ("controller_node", "control.supervisor.cycles", pv(2.5), "wrong type (float for int)"),
    ("controller_node", "control.retraction.controller", pv("pid"), "unknown choice"),
    ("controller_node", "control.supervisor.min_length", pv(200.0), "min_length > max_length"),
    ("controller_node", "config", pv("/tmp/other.yaml"), "config at run time"),
    ("reeling_node", "control.reeling.torque_rate", pv(-5.0), "out of range"),
    ("reeling_node", "control.reeling.retraction_speed", pv(0.0), "out of range (open bound)"),
    ("reeling_node", "control.reeling.torque_max", pv(True), "wrong type (bool)"),
    ("reeling_node", "control.reeling.retraction_mode", pv("winch"), "unknown choice"),
    ("reeling_node", "control.reeling.torque_min", pv(500.0), "torque_min > torque_max"),
    ("reeling_node", "control.reeling.torque_max", pv(600.0), "above main_drum.torque_max"),
    ("reeling_node", "config", pv("/tmp/other.yaml"), "config at run time"),
    ("sim_node", "sim.realtime_factor", pv(500.0), "above the descriptor's range"),
    ("sim_node", "sim.lockstep_deadline", pv(0.0), "out of range (open bound)"),
    ("sim_node", "sim.duration", pv("long"), "wrong type (text)"),
    ("sim_node", "sim.mode", pv("turbo"), "unknown choice"),
    ("sim_node", "sim.initial.r", pv(1.5), "below sim.min_tether_length"),
    ("sim_node", "sim.seed", pv(5), "read at start only"),
    ("sim_node", "config", pv("/tmp/other.yaml"), "config at run time"),
]


@pytest.mark.parametrize(
    "node, name, value, what", BAD_PARAMS, ids=[f"{c[0]}-{c[1]}-{c[3]}" for c in BAD_PARAMS]
)
def test_bad_run_time_parameter_is_rejected_and_the_old_value_stays(graph, node, name, value, what):
    h = graph.sides[node]
    before = h.get_param(name)
    assert before.type != ParameterType.PARAMETER_NOT_SET, f"{node} has no parameter {name}"
    res = h.set_param(name, value)
    p = Problems()
    p.check(not res.successful, f"{name} = {pv_python(value)!r} ({what}) was accepted")
    p.check(
        name in res.reason,
        f"{name} = {pv_python(value)!r} ({what}): the reason "
        f"{res.reason!r} does not name the parameter",
    )
    after = h.get_param(name)
    p.check(
        pv_python(after) == pv_python(before),
        f"{name}: {pv_python(before)!r} -> {pv_python(after)!r} after a rejected change",
    )
    _alive(graph, node, p)
    p.done()


GOOD_PARAMS = {
    "estimator_node": [("estimator.wind_hold", 30.0)],
    "controller_node": [
        ("control.supervisor.estimate_timeout", 0.7),
        ("control.retraction.k_sf", [-1.5, -4.6]),
    ],
    "reeling_node": [("control.reeling.torque_rate", 300.0)],
    "sim_node": [("sim.realtime_factor", 2.0)],
}


@pytest.mark.parametrize("node", NODES)
def test_valid_run_time_parameter_change_is_accepted(graph, node):
    h = graph.sides[node]
    p = Problems()
    for name, value in GOOD_PARAMS[node]:
        before = pv_python(h.get_param(name))
        res = h.set_param(name, pv(value))
        if p.check(res.successful, f"{name} = {value!r} rejected: {res.reason!r}"):
            p.check(pv_python(h.get_param(name)) == value, f"{name}: {h.get_param(name)}")
            back = h.set_param(name, pv(before))
            p.check(back.successful, f"{name} back to {before!r} rejected: {back.reason!r}")
        p.check(pv_python(h.get_param(name)) == before, f"{name} not back to {before!r}")
    _alive(graph, node, p)
    p.done()


# ========================================================================= parameter files
@pytest.mark.parametrize("node", NODES)
def test_bad_parameter_file_exits_2_naming_the_problem(graph, node):
    what, _, texts = BAD_CONFIGS[node]
    proc, path = graph.bad[node]
    try:
        code = proc.wait(timeout=90.0)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{node} with a parameter file ({what}) still runs:\n{proc.output()}")
    out = proc.output()
    assert code == 2, f"{node}, {what}: exit code {code}\n{out}"
    for text in (str(path), *texts):
        assert text in out, f"{node}, {what}: {text!r} not in the output:\n{out}"
    assert f"{node}: error:" in out, out
    assert "Traceback" not in out, out


# ===================================================================================== end
def test_diagnostics_levels_are_status_levels(graph):
    """Every /diagnostics status received during the module has the level OK, WARN, ERROR
    or STALE (0-3): a consumer reads the rejections above through it."""
    p = Problems()
    for name in NODES:
        diags = graph.sides[name].diags
        if not p.check(bool(diags), f"{name}: no /diagnostics received"):
            continue
        wrong = [d for d in diags if d["_level"] not in LEVELS]
        bad = sorted({(d["_level"], d["_message"]) for d in wrong})
        p.check(
            not bad,
            f"{name}: {len(wrong)} of {len(diags)} statuses "
            f"with a level that is not 0-3 (level, message): {bad[:6]}",
        )
    p.done()


def test_every_node_survived_and_stops_cleanly(graph):
    p = Problems()
    for name in NODES:
        proc = graph.procs[name]
        if not p.check(proc.alive(), f"{name} is not running"):
            continue
        code = proc.stop(signal.SIGINT)
        out = proc.output()
        p.check(code == 0, f"{name}: exit code {code}\n{out[-3000:]}")
        p.check("Traceback" not in out, f"{name}: a traceback in its output:\n{out[-3000:]}")
    p.done()
