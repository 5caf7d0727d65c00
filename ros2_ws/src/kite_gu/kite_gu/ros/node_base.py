"""What every kite_gu node shares: parameters from the typed records, diagnostics, main().

Parameters: each node declares the leaves of the :class:`SystemParams` sections it uses as ROS
parameters named by their dotted path (``control.retraction.controller``), with a descriptor
carrying the unit, the allowed range and the description from the record's metadata. Defaults
come from the YAML file in the parameter ``config`` (default: the package's
``config/system.yaml``, a SystemParams file); ``--ros-args -p name:=value`` or a ROS
``--params-file`` override single values. The result is validated as a whole at start: a bad
value, an unknown choice or an inconsistent combination ends the process with exit code 2 and
a message naming the field. Run-time changes through the parameter services are validated the
same way; a rejected change leaves the old value.
"""

from __future__ import annotations

import array
import dataclasses
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (
    FloatingPointRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter

from kite_gu.core.errors import ConfigError
from kite_gu.core.params import SystemParams, load_params, replace_path, to_mapping

from . import interface as itf
from . import spin
from .vocab import ERROR, OK, matched_key, topic_key


def default_config_path() -> str:
    """The package's ``config/system.yaml`` (installed share directory, else the source tree)."""
    try:
        from ament_index_python.packages import get_package_share_directory

        p = Path(get_package_share_directory("kite_gu")) / "config" / "system.yaml"
        if p.exists():
            return str(p)
    except Exception:  # noqa: BLE001 - not installed: fall back to the source tree
        pass
    return str(Path(__file__).resolve().parents[2] / "config" / "system.yaml")


def _leaves(record: Any, prefix: str = ""):
    for f in dataclasses.fields(record):
        value = getattr(record, f.name)
        name = prefix + f.name
        if dataclasses.is_dataclass(value):
            yield from _leaves(value, name + ".")
        elif "items" in f.metadata:
            continue  # lists of records (gusts, ...) only through the YAML file
        else:
            yield name, value, f.metadata


def _descriptor(name: str, value: Any, meta: dict) -> ParameterDescriptor:
    unit = meta.get("unit", "")
    text = meta.get("doc", "")
    lo, hi = meta.get("lo"), meta.get("hi")
    rng = ""
    if lo is not None or hi is not None:
        rng = f"; allowed {'(' if meta.get('lo_open') else '['}{lo if lo is not None else '-inf'}"
        rng += f", {hi if hi is not None else 'inf'}{')' if meta.get('hi_open') else ']'}"
    # dynamic typing: a value of the wrong type reaches the records' validation, whose message
    # names the field (rclpy's own type check does not)
    d = ParameterDescriptor(name=name, description=f"{text} [{unit}]{rng}", dynamic_typing=True)
    if isinstance(value, float) and lo is not None and hi is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi))]
    if "choices" in meta:
        d.additional_constraints = "one of " + ", ".join(meta["choices"])
    return d


def _ros_value(value: Any) -> Any:
    if isinstance(value, tuple):
        return [float(v) for v in value]
    return value


class KiteNode(Node):
    """Base of the kite_gu nodes: validated parameters, diagnostics, safe callbacks.

    Parameters
    ----------
    name : str
        node name
    sections : tuple of str
        the SystemParams sections this node declares as ROS parameters
    """

    def __init__(self, name: str, sections: tuple[str, ...]):
        super().__init__(name)
        self.declare_parameter(
            "config",
            default_config_path(),
            ParameterDescriptor(description="SystemParams YAML file with the defaults [path]"),
        )
        path = self.get_parameter("config").value
        try:
            base = load_params(path)
        except ConfigError as exc:
            raise SystemExit(self._fatal(f"parameter file: {exc}")) from None
        self._sections = sections
        self._names: list[str] = []
        overrides: dict[str, Any] = {}
        for section in sections:
            for leaf, value, meta in _leaves(getattr(base, section), section + "."):
                try:
                    p = self.declare_parameter(
                        leaf, _ros_value(value), _descriptor(leaf, value, meta)
                    )
                except ParameterException as exc:  # out of the descriptor's range, wrong type
                    raise SystemExit(self._fatal(f"parameter {leaf}: {exc}")) from None
                self._names.append(leaf)
                if p.value != _ros_value(value):
                    overrides[leaf] = p.value
        try:
            params = base
            for leaf, v in overrides.items():
                params = replace_path(params, leaf, _plain(v))
            params = load_params(to_mapping(params))  # whole-record cross checks
        except ConfigError as exc:
            raise SystemExit(self._fatal(f"parameters: {exc}")) from None
        self.params: SystemParams = params
        self.add_on_set_parameters_callback(self._on_set)
        self._diag_pub = self.create_publisher(DiagnosticArray, itf.DIAGNOSTICS, 10)
        # wall clock: health is reported while sim time stands still (a stopped sim, a cut link)
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._diag_timer = self.create_timer(1.0, self._publish_diagnostics, clock=self.steady)
        self._watch: dict[str, list] = {}  # input -> [timeout, last wall time, lost]
        self._watch_timer = None
        self.counters: dict[str, int] = {}
        self.diag_level = OK  # a DiagnosticStatus level (kite_gu.ros.vocab)
        self.diag_message = "ok"

    # ------------------------------------------------------------------------------ params
    def declare_lockstep(self) -> bool:
        """Declare the control nodes' parameter ``lockstep`` (default: ``use_sim_time``) and
        return it (also as ``self.lockstep``)."""
        sim_time = bool(self.get_parameter("use_sim_time").value)
        desc = ParameterDescriptor(
            description="the ground unit waits for this node's answers each step (sim_node in "
            "lockstep): inputs are taken once the outputs reach their partner, and a step "
            "waits for the controller's output of the step before; default: use_sim_time "
            "[bool]",
            read_only=True,
        )
        try:
            value = self.declare_parameter("lockstep", sim_time, desc).value
        except Exception as exc:  # noqa: BLE001 - rclpy raises InvalidParameterTypeException
            raise SystemExit(self._fatal(f"parameter lockstep: {exc}")) from None
        if not isinstance(value, bool):
            raise SystemExit(self._fatal(f"parameter lockstep: need true or false, got {value!r}"))
        self.lockstep = value
        return value

    def follow_controller(self, wait_wall: float, on_step: Callable[[], None]):
        """Subscribe the controller's stamped ``/controller/state`` and latched
        ``/controller/phase`` into a :class:`~kite_gu.ros.previous_step.PreviousStep` (which the
        node asks which controller step its step goes by); ``on_step()`` after each state taken
        (a waiting step may go on). Malformed ones are refused and counted."""
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String

        from . import codecs
        from .previous_step import PreviousStep
        from .vocab import Phase

        follow = PreviousStep(wait_wall)

        def on_phase(msg: String) -> None:
            phase = Phase.parse(msg.data)
            if phase is None:
                self.count("rejected_phases")
                self.diag_message = f"rejected phase {msg.data!r}"
                return
            follow.latched(phase)

        def on_state(data: bytes) -> None:
            step = codecs.control_step(data)
            if isinstance(step, str):
                self.count("rejected_controller_states")
                self.diag_message = f"rejected /controller/state: {step}"
                return
            follow.add(step)
            on_step()

        self.create_subscription(
            String, itf.relative(itf.PHASE), self.guarded(on_phase), itf.LATCHED_QOS
        )
        self.create_subscription(
            JointState,
            itf.relative(itf.CONTROLLER_STATE),
            self.guarded(on_state),
            itf.STREAM_QOS,
            raw=True,
        )
        return follow

    def _fatal(self, text: str) -> int:
        self.get_logger().fatal(text)
        print(f"{self.get_name()}: error: {text}", file=sys.stderr)
        return 2

    def _on_set(self, changes) -> SetParametersResult:
        params = self.params
        try:
            for p in changes:
                if p.name == "config":
                    return SetParametersResult(
                        successful=False, reason="config is read at start only"
                    )
                if p.name not in self._names:
                    continue  # use_sim_time and other ROS parameters
                v = p.value
                if p.type_ == ParameterType.PARAMETER_NOT_SET:
                    return SetParametersResult(successful=False, reason=f"{p.name}: cannot unset")
                params = replace_path(params, p.name, _plain(v))
            params = load_params(to_mapping(params))
        except ConfigError as exc:
            self.get_logger().warning(f"rejected parameter change: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        old = self.params
        self.params = params
        try:
            self.on_params_changed(old, params)
        except ConfigError as exc:
            self.params = old
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def on_params_changed(self, old: SystemParams, new: SystemParams) -> None:
        """Apply a validated change (subclasses rebuild what depends on it)."""

    # ------------------------------------------------------------------------- diagnostics
    def count(self, key: str, n: int = 1) -> None:
        self.counters[key] = self.counters.get(key, 0) + n

    def diagnostic_values(self) -> dict[str, Any]:
        return {}

    def create_publisher(self, msg_type, topic, qos_profile, **kw):
        """rclpy's, with a matched-event callback: when the subscriptions this publisher has
        matched change, the node's diagnostics go out at once, with each publisher's count
        (:func:`kite_gu.ros.vocab.matched_key`). The launcher waits on those counts before a
        run starts (``kite_gu.graph.observe``): a subscription the graph shows is not yet one
        a writer sends to (a viewer whose subscription the estimator's writer matched 0.65 s
        after the graph showed it missed the first 4 s of estimates, 2026-12-25)."""
        if kw.get("event_callbacks") is None:
            kw["event_callbacks"] = PublisherEventCallbacks(matched=self._on_matched)
        return super().create_publisher(msg_type, topic, qos_profile, **kw)

    def _on_matched(self, _status) -> None:
        if getattr(self, "_diag_pub", None) is not None:
            self._publish_diagnostics()

    def matched(self) -> dict[str, int]:
        """``{diagnostic key: subscriptions matched}`` of this node's publishers."""
        return {
            matched_key(p.topic_name): p.get_subscription_count()
            for p in self.publishers
            if p.topic_name != "/parameter_events"
        }

    def _publish_diagnostics(self) -> None:
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        st = DiagnosticStatus(
            level=_level_byte(self.diag_level),
            name=itf.status_name(self.get_name(), self.get_namespace()),
            message=self.diag_message,
            hardware_id="kite_gu",
        )
        values = dict(self.counters)
        values.update(self.diagnostic_values())
        values.update(self.matched())
        st.values = [KeyValue(key=k, value=_fmt(v)) for k, v in values.items()]
        arr.status = [st]
        self._diag_pub.publish(arr)

    # ------------------------------------------------------------------------- watchdogs
    def watch_input(self, name: str, timeout: float) -> None:
        """Watch an input on the wall clock: :meth:`on_input_lost` once no :meth:`fed` for
        ``timeout`` seconds, :meth:`on_input_back` at the next :meth:`fed`. Armed by the first
        :meth:`fed` (a graph still starting up is not a lost input)."""
        self._watch[name] = [timeout, None, False]
        if self._watch_timer is None:
            self._watch_timer = self.create_timer(
                0.05, self.guarded(self._check_inputs), clock=self.steady
            )

    def fed(self, name: str) -> None:
        """An input arrived."""
        w = self._watch.get(name)
        if w is None:
            return
        w[1] = time.monotonic()
        if w[2]:
            w[2] = False
            self.count(topic_key("input_back", name))
            self.get_logger().info(f"{name} is back")
            self.on_input_back(name)

    def input_lost(self) -> list[str]:
        """The watched inputs that are lost now."""
        return [n for n, w in self._watch.items() if w[2]]

    def _check_inputs(self) -> None:
        now = time.monotonic()
        for name, w in self._watch.items():
            if w[1] is not None and not w[2] and now - w[1] > w[0]:
                w[2] = True
                self.count(topic_key("input_lost", name))
                self.get_logger().warning(f"no {name} for {now - w[1]:.2f} s (wall)")
                self.on_input_lost(name, now - w[1])

    def on_input_lost(self, name: str, age: float) -> None:
        """A watched input stopped (subclasses: the safe reaction)."""

    def on_input_back(self, name: str) -> None:
        """A lost input came back."""

    def guarded(self, fn: Callable) -> Callable:
        """Wrap a callback: an exception is logged and counted, the node stays up."""

        def wrapper(*args):
            try:
                return fn(*args)
            except Exception as exc:  # noqa: BLE001 - a callback must never kill the node
                if not self.context.ok():
                    return None  # shutting down: publishers are gone, nothing to answer
                self.count("callback_errors")
                self.diag_level = ERROR
                self.diag_message = f"callback error: {exc!r}"
                self.get_logger().error(f"{fn.__name__}: {exc!r}")
                try:
                    self.on_callback_error(exc)
                except Exception as again:  # noqa: BLE001 - the safe answer failed too
                    self.get_logger().error(f"{fn.__name__}: no safe answer: {again!r}")
                return None

        wrapper.__name__ = getattr(fn, "__name__", "callback")
        return wrapper

    def on_callback_error(self, exc: Exception) -> None:
        """Publish a safe command (subclasses)."""


def _plain(v: Any) -> Any:
    """A parameter value as the records take it: arrays (rclpy gives ``array.array``) as
    lists."""
    if isinstance(v, (list, tuple, array.array)):
        return list(v)
    return v


def _level_byte(level: int | bytes) -> bytes:
    """A diagnostic level as the byte DiagnosticStatus carries (an int is not converted by
    the message: DiagnosticStatus(level=1) serializes a garbage byte)."""
    if isinstance(level, bytes):
        return level
    return bytes([int(level)])


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.6g}"
    return str(v)


# ------------------------------------------------------------------- plain node parameters
def declare(node, name: str, default: Any, description: str) -> Any:
    """Declare a read-at-start parameter that is not a :class:`SystemParams` leaf (the
    recorder's and the replay's own) and return its value.

    ``default`` fixes the kind: ``list`` (string array, ``[]`` or unset = empty), ``float``
    (an integer value is accepted), ``bool``, ``int`` or ``str``. A value of the wrong kind
    raises ``SystemExit(2)`` with a message naming the parameter.
    """
    desc = ParameterDescriptor(description=description, read_only=False)
    if isinstance(default, list):
        p = node.declare_parameter(name, Parameter.Type.STRING_ARRAY, desc)
        value = p.value
        return list(value) if value else list(default)
    if isinstance(default, float):
        desc.dynamic_typing = True
        value = node.declare_parameter(name, default, desc).value
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise SystemExit(node._fatal(f"parameter {name}: need a number, got {value!r}"))
        return float(value)
    try:
        return node.declare_parameter(name, default, desc).value
    except Exception as exc:  # noqa: BLE001 - rclpy raises InvalidParameterTypeException
        raise SystemExit(node._fatal(f"parameter {name}: {exc}")) from None


def read_only_guard(names: set[str]):
    """An on-set-parameters callback refusing changes of ``names`` at run time."""

    def guard(changes) -> SetParametersResult:
        for p in changes:
            if p.name in names:
                return SetParametersResult(
                    successful=False, reason=f"{p.name} is read at start only"
                )
        return SetParametersResult(successful=True)

    return guard


def run_node(factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """``main()`` of a node: init, create, spin, clean shutdown on SIGINT and SIGTERM; exit
    code 2 when the parameters are refused (the loop of every process: :mod:`.spin`)."""
    return spin.run([factory], args)
