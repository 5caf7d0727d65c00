"""A ``ros2`` command for machines without a ROS 2 install: the subset this stack's users need,
with ros2cli's syntax and output shape.

No ROS 2 CLI is on the package registries; ``env.sh`` puts ``scripts/bin/ros2`` (which runs
this module) on ``PATH`` only when no ``ros2`` command is there already, so a real ROS 2
install is never shadowed. Implemented::

    ros2 run PKG EXE [args]                     the console script PKG/lib/PKG/EXE
    ros2 node list
    ros2 topic list [-t]
    ros2 topic info TOPIC [-v]
    ros2 topic echo TOPIC [--once] [--field F]
    ros2 topic hz TOPIC [--window N]
    ros2 param list NODE
    ros2 param get NODE NAME
    ros2 param set NODE NAME VALUE               through the node's parameter services: the
    ros2 param dump NODE                         node's validation answers
    ros2 bag info BAG
    ros2 bag play BAG [--rate R] [--clock] [--topics T ...]   through replay_node

Anything else says so and exits 2. Graph queries spin ``KITE_ROS2_SPIN_TIME`` seconds (default
2, as ros2cli without its daemon) for discovery first.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

VERBS = {
    "run": (),
    "node": ("list",),
    "topic": ("list", "info", "echo", "hz"),
    "param": ("list", "get", "set", "dump"),
    "bag": ("info", "play"),
}
EXIT_UNSUPPORTED = 2


def _unsupported(what: str) -> int:
    subset = "; ".join(f"{v} {'|'.join(s)}".strip() for v, s in VERBS.items())
    print(
        f"ros2: '{what}' is not part of the subset this command implements here "
        f"(no ROS 2 CLI is installed): {subset}",
        file=sys.stderr,
    )
    return EXIT_UNSUPPORTED


# ------------------------------------------------------------------------------ messages
def message_class(type_name: str):
    """``sensor_msgs/msg/JointState`` -> the Python class."""
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def to_plain(msg: Any) -> Any:
    """A message as plain data (dicts, lists, numbers, strings), field order kept."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {f: to_plain(getattr(msg, f)) for f in msg.get_fields_and_field_types()}
    if isinstance(msg, bytes):  # a byte or char field: its value (uint8[] as a list)
        return msg[0] if len(msg) == 1 else list(msg)
    if isinstance(msg, (list, tuple)) or type(msg).__name__ in ("array", "ndarray"):
        return [to_plain(v) for v in msg]
    return msg


def _yaml_scalar(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if math.isnan(v):
            return ".nan"
        if math.isinf(v):
            return ".inf" if v > 0 else "-.inf"
        return repr(v)
    if isinstance(v, str):
        return "''" if v == "" else repr(v) if any(c in v for c in ":#'\"\n") else v
    return str(v)


def to_yaml(data: Any, indent: int = 0) -> str:
    """ros2 topic echo's layout: nested keys, ``- value`` for sequences."""
    pad = "  " * indent
    if isinstance(data, dict):
        lines = []
        for k, v in data.items():
            if isinstance(v, dict):
                lines.append(f"{pad}{k}:")
                lines.append(to_yaml(v, indent + 1))
            elif isinstance(v, list):
                if not v:
                    lines.append(f"{pad}{k}: []")
                else:
                    lines.append(f"{pad}{k}:")
                    lines.append(to_yaml(v, indent))
            else:
                lines.append(f"{pad}{k}: {_yaml_scalar(v)}")
        return "\n".join(lines)
    if isinstance(data, list):
        lines = []
        for v in data:
            if isinstance(v, dict):
                body = to_yaml(v, indent + 1).lstrip()
                lines.append(f"{pad}- {body}")
            else:
                lines.append(f"{pad}- {_yaml_scalar(v)}")
        return "\n".join(lines)
    return pad + _yaml_scalar(data)


def field(data: Any, path: str) -> Any:
    for key in path.split("."):
        data = data[int(key)] if isinstance(data, list) else data[key]
    return data


# ---------------------------------------------------------------------------------- graph
class Session:
    """An rclpy node of its own for one command."""

    def __init__(self, spin_time: float):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.rclpy = rclpy
        rclpy.init()
        self.node = rclpy.create_node(f"_ros2cli_{os.getpid()}")
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.spin_time = spin_time

    def settle(self, until=lambda: False) -> None:
        """Spin up to ``spin_time`` seconds (discovery), or until ``until()``."""
        end = time.monotonic() + self.spin_time
        while time.monotonic() < end and not until():
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown()

    def __enter__(self) -> Session:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _full(ns: str, name: str) -> str:
    return (ns.rstrip("/") + "/" + name) if ns != "/" else "/" + name


def node_list(s: Session) -> int:
    s.settle()
    own = s.node.get_name()
    names = sorted(_full(ns, n) for n, ns in s.node.get_node_names_and_namespaces() if n != own)
    print("\n".join(names))
    return 0


def topic_list(s: Session, types: bool) -> int:
    s.settle()
    for name, kinds in sorted(s.node.get_topic_names_and_types()):
        print(f"{name} [{', '.join(kinds)}]" if types else name)
    return 0


def _types_of(s: Session, topic: str) -> list[str]:
    return dict(s.node.get_topic_names_and_types()).get(topic, [])


def _qos_text(q) -> list[str]:
    def d(x):
        return f"{x.nanoseconds} nanoseconds" if hasattr(x, "nanoseconds") else str(x)

    return [
        "  QoS profile:",
        f"    Reliability: {q.reliability.name}",
        f"    History (Depth): {q.history.name} ({q.depth})",
        f"    Durability: {q.durability.name}",
        f"    Lifespan: {d(q.lifespan)}",
        f"    Deadline: {d(q.deadline)}",
        f"    Liveliness: {q.liveliness.name}",
        f"    Liveliness lease duration: {d(q.liveliness_lease_duration)}",
    ]


def topic_info(s: Session, topic: str, verbose: bool) -> int:
    s.settle(lambda: bool(_types_of(s, topic)))
    kinds = _types_of(s, topic)
    if not kinds:
        print(f"Unknown topic '{topic}'", file=sys.stderr)
        return 1

    def named() -> bool:  # an endpoint's node name reaches this process a moment after it
        infos = s.node.get_publishers_info_by_topic(topic)
        infos += s.node.get_subscriptions_info_by_topic(topic)
        return all(i.node_name != "_NODE_NAME_UNKNOWN_" for i in infos)

    if verbose:
        s.settle(named)
    pubs = s.node.get_publishers_info_by_topic(topic)
    own = s.node.get_name()
    subs = [i for i in s.node.get_subscriptions_info_by_topic(topic) if i.node_name != own]
    print(f"Type: {', '.join(kinds)}")
    print()
    print(f"Publisher count: {len(pubs)}")
    print()
    for info in pubs if verbose else ():
        _endpoint(info, "PUBLISHER")
    print(f"Subscription count: {len(subs)}")
    print()
    for info in subs if verbose else ():
        _endpoint(info, "SUBSCRIPTION")
    return 0


def _endpoint(info, kind: str) -> None:
    gid = ".".join(f"{b:02x}" for b in info.endpoint_gid)
    print(f"Node name: {info.node_name}")
    print(f"Node namespace: {info.node_namespace}")
    print(f"Topic type: {info.topic_type}")
    print(f"Topic type hash: {getattr(info, 'topic_type_hash', '')}")
    print(f"Endpoint type: {kind}")
    print(f"GID: {gid}")
    print("\n".join(_qos_text(info.qos_profile)))
    print()


def _subscribe(s: Session, topic: str, callback):
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    # until a publisher is seen (a subscriber may make the type known first): its QoS decides
    s.settle(lambda: bool(s.node.get_publishers_info_by_topic(topic)))
    kinds = _types_of(s, topic)
    if not kinds:
        print(f"Could not determine the type for the passed topic '{topic}'", file=sys.stderr)
        return None
    pubs = s.node.get_publishers_info_by_topic(topic)
    q = QoSProfile(depth=100)
    if pubs and all(p.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for p in pubs):
        q.reliability = ReliabilityPolicy.BEST_EFFORT
    if pubs and all(p.qos_profile.durability.name == "TRANSIENT_LOCAL" for p in pubs):
        from rclpy.qos import DurabilityPolicy

        q.durability = DurabilityPolicy.TRANSIENT_LOCAL
    return s.node.create_subscription(message_class(kinds[0]), topic, callback, q)


def topic_echo(s: Session, topic: str, once: bool, path: str | None) -> int:
    done = []

    def show(msg) -> None:
        data = to_plain(msg)
        if path:
            try:
                data = field(data, path)
            except (KeyError, IndexError, ValueError):
                print(f"Invalid field '{path}'", file=sys.stderr)
                done.append(1)
                return
        print(to_yaml(data) if isinstance(data, (dict, list)) else _yaml_scalar(data))
        print("---", flush=True)
        done.append(0)

    if _subscribe(s, topic, show) is None:
        return 1
    try:
        while not (once and done):
            s.executor.spin_once(timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    return done[-1] if done else 0


def topic_hz(s: Session, topic: str, window: int, duration: float | None) -> int:
    stamps: list[float] = []

    def tick(_msg) -> None:
        stamps.append(time.monotonic())
        del stamps[:-window]

    if _subscribe(s, topic, tick) is None:
        return 1
    t0 = time.monotonic()
    last_print = t0
    try:
        while duration is None or time.monotonic() - t0 < duration:
            s.executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            if now - last_print >= 1.0:
                last_print = now
                if len(stamps) < 2:
                    print("no new messages", flush=True)
                    continue
                gaps = [b - a for a, b in zip(stamps, stamps[1:], strict=False)]
                mean = statistics.fmean(gaps)
                sd = statistics.pstdev(gaps)
                print(f"average rate: {1.0 / mean:.3f}", flush=True)
                print(
                    f"\tmin: {min(gaps):.3f}s max: {max(gaps):.3f}s std dev: {sd:.5f}s "
                    f"window: {len(stamps)}",
                    flush=True,
                )
    except KeyboardInterrupt:
        pass
    return 0


# ----------------------------------------------------------------------------- parameters
def _client(s: Session, node: str, srv: str, kind):
    cli = s.node.create_client(kind, f"{node.rstrip('/')}/{srv}")
    if not cli.wait_for_service(timeout_sec=max(s.spin_time, 5.0)):
        print(f"Node not found: {node}", file=sys.stderr)
        return None
    return cli


def _call(s: Session, cli, request):
    future = cli.call_async(request)
    end = time.monotonic() + 10.0
    while not future.done() and time.monotonic() < end:
        s.executor.spin_once(timeout_sec=0.05)
    return future.result() if future.done() else None


def _value(pv) -> Any:
    """``rcl_interfaces/ParameterValue`` -> (python value, ros2cli's kind word)."""
    from rcl_interfaces.msg import ParameterType as T

    table = {
        T.PARAMETER_BOOL: ("bool_value", "Boolean value is"),
        T.PARAMETER_INTEGER: ("integer_value", "Integer value is"),
        T.PARAMETER_DOUBLE: ("double_value", "Double value is"),
        T.PARAMETER_STRING: ("string_value", "String value is"),
        T.PARAMETER_BYTE_ARRAY: ("byte_array_value", "Byte values are"),
        T.PARAMETER_BOOL_ARRAY: ("bool_array_value", "Boolean values are"),
        T.PARAMETER_INTEGER_ARRAY: ("integer_array_value", "Integer values are"),
        T.PARAMETER_DOUBLE_ARRAY: ("double_array_value", "Double values are"),
        T.PARAMETER_STRING_ARRAY: ("string_array_value", "String values are"),
    }
    if pv.type not in table:
        return None, "Parameter not set"
    attr, word = table[pv.type]
    return getattr(pv, attr), word


def param_list(s: Session, node: str) -> int:
    from rcl_interfaces.srv import ListParameters

    cli = _client(s, node, "list_parameters", ListParameters)
    if cli is None:
        return 1
    res = _call(s, cli, ListParameters.Request())
    if res is None:
        return 1
    for name in sorted(res.result.names):
        print(f"  {name}")
    return 0


def param_get(s: Session, node: str, name: str) -> int:
    from rcl_interfaces.srv import GetParameters

    cli = _client(s, node, "get_parameters", GetParameters)
    if cli is None:
        return 1
    res = _call(s, cli, GetParameters.Request(names=[name]))
    if res is None or not res.values:
        return 1
    value, word = _value(res.values[0])
    if value is None:
        print("Parameter not set.")
        return 1
    print(f"{word}: {value}")
    return 0


def parse_value(text: str):
    """``ros2 param set``'s reading of VALUE: YAML (true, 3, 0.5, [1.0, 2.0], text)."""
    import yaml
    from rcl_interfaces.msg import ParameterType as T
    from rcl_interfaces.msg import ParameterValue

    v = yaml.safe_load(text)
    pv = ParameterValue()
    if isinstance(v, bool):
        pv.type, pv.bool_value = T.PARAMETER_BOOL, v
    elif isinstance(v, int):
        pv.type, pv.integer_value = T.PARAMETER_INTEGER, v
    elif isinstance(v, float):
        pv.type, pv.double_value = T.PARAMETER_DOUBLE, v
    elif isinstance(v, list) and v and all(isinstance(x, bool) for x in v):
        pv.type, pv.bool_array_value = T.PARAMETER_BOOL_ARRAY, v
    elif isinstance(v, list) and v and all(isinstance(x, int) for x in v):
        pv.type, pv.integer_array_value = T.PARAMETER_INTEGER_ARRAY, v
    elif isinstance(v, list) and v and all(isinstance(x, (int, float)) for x in v):
        pv.type, pv.double_array_value = T.PARAMETER_DOUBLE_ARRAY, [float(x) for x in v]
    elif isinstance(v, list) and all(isinstance(x, str) for x in v):
        pv.type, pv.string_array_value = T.PARAMETER_STRING_ARRAY, v
    else:
        pv.type, pv.string_value = T.PARAMETER_STRING, text
    return pv


def param_set(s: Session, node: str, name: str, text: str) -> int:
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters

    cli = _client(s, node, "set_parameters", SetParameters)
    if cli is None:
        return 1
    req = SetParameters.Request(parameters=[Parameter(name=name, value=parse_value(text))])
    res = _call(s, cli, req)
    if res is None:
        return 1
    r = res.results[0]
    if r.successful:
        print("Set parameter successful")
        return 0
    print(f"Setting parameter failed: {r.reason}")
    return 1


def param_dump(s: Session, node: str) -> int:
    import yaml
    from rcl_interfaces.srv import GetParameters, ListParameters

    lc = _client(s, node, "list_parameters", ListParameters)
    gc = _client(s, node, "get_parameters", GetParameters) if lc else None
    if gc is None:
        return 1
    names = sorted(_call(s, lc, ListParameters.Request()).result.names)
    values = _call(s, gc, GetParameters.Request(names=names)).values
    params: dict = {}
    for name, pv in zip(names, values, strict=True):
        value, _ = _value(pv)
        if value is None:
            continue
        params[name] = list(value) if not isinstance(value, (bool, int, float, str)) else value
    full = node if node.startswith("/") else "/" + node
    print(yaml.safe_dump({full: {"ros__parameters": params}}, sort_keys=True), end="")
    return 0


# ------------------------------------------------------------------------------------ bag
def bag_info(path: str) -> int:
    from kite_gu import bag as kbag

    try:
        info = kbag.bag_info(path)
    except kbag.BagError as exc:
        print(f"ros2 bag info: {exc}", file=sys.stderr)
        return 1
    p = Path(path)
    files = sorted(x.name for x in p.glob("*.mcap")) if p.is_dir() else [p.name]
    size = sum((p / f).stat().st_size for f in files) if p.is_dir() else p.stat().st_size
    start = info["start_ns"]
    end = start + int(round(info["duration_s"] * 1e9))

    def when(ns: int) -> str:
        t = time.strftime("%b %e %Y %H:%M:%S", time.localtime(ns // 1_000_000_000))
        return f"{t}.{ns % 1_000_000_000:09d} ({ns // 1_000_000_000}.{ns % 1_000_000_000:09d})"

    pad = " " * 19
    print(f"Files:             {f'{chr(10)}{pad}'.join(files)}")
    print(f"Bag size:          {size / 2**20:.1f} MiB")
    print("Storage id:        mcap")
    print(f"Duration:          {info['duration_s']:.9f}s")
    print(f"Start:             {when(start)}")
    print(f"End:               {when(end)}")
    print(f"Messages:          {info['messages']}")
    lines = [
        f"Topic: {t} | Type: {d['type']} | Count: {d['count']} | Serialization Format: cdr"
        for t, d in info["topics"].items()
    ]
    print("Topic information: " + f"\n{pad}".join(lines))
    return 0


def bag_play(path: str, rate: float, clock: bool, topics: list[str]) -> int:
    argv = [
        "-p",
        f"bag:={path}",
        "-p",
        f"rate:={rate!r}",
        "-p",
        f"publish_clock:={str(clock).lower()}",
    ]
    if topics:
        argv += ["-p", "topics:=[" + ", ".join(f'"{t}"' for t in topics) + "]"]
    return run("kite_gu", "replay_node", ["--ros-args", *argv])


# ------------------------------------------------------------------------------------ run
def run(pkg: str, exe: str, args: list[str]) -> int:
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        prefix = Path(get_package_prefix(pkg))
    except PackageNotFoundError:
        print(f"Package '{pkg}' not found", file=sys.stderr)
        return 1
    path = prefix / "lib" / pkg / exe
    if not path.is_file():
        print(f"No executable found: {pkg} {exe}", file=sys.stderr)
        return 1
    sys.stdout.flush()
    os.execv(str(path), [str(path), *args])
    return 0  # not reached


# ----------------------------------------------------------------------------------- main
def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="ros2", description=__doc__.split("\n\n")[0])
    verbs = ap.add_subparsers(dest="verb")
    r = verbs.add_parser("run", help="run an executable of a package")
    r.add_argument("package")
    r.add_argument("executable")
    r.add_argument("argv", nargs=argparse.REMAINDER)
    n = verbs.add_parser("node").add_subparsers(dest="sub")
    n.add_parser("list")
    t = verbs.add_parser("topic").add_subparsers(dest="sub")
    tl = t.add_parser("list")
    tl.add_argument("-t", "--show-types", action="store_true")
    ti = t.add_parser("info")
    ti.add_argument("topic")
    ti.add_argument("-v", "--verbose", action="store_true")
    te = t.add_parser("echo")
    te.add_argument("topic")
    te.add_argument("--once", action="store_true")
    te.add_argument("--field")
    th = t.add_parser("hz")
    th.add_argument("topic")
    th.add_argument("--window", "-w", type=int, default=10000)
    th.add_argument("--duration", type=float, help=argparse.SUPPRESS)  # tests
    p = verbs.add_parser("param").add_subparsers(dest="sub")
    p.add_parser("list").add_argument("node")
    pg = p.add_parser("get")
    pg.add_argument("node")
    pg.add_argument("name")
    ps = p.add_parser("set")
    ps.add_argument("node")
    ps.add_argument("name")
    ps.add_argument("value")
    p.add_parser("dump").add_argument("node")
    b = verbs.add_parser("bag").add_subparsers(dest="sub")
    b.add_parser("info").add_argument("bag")
    bp = b.add_parser("play")
    bp.add_argument("bag")
    bp.add_argument("--rate", "-r", type=float, default=1.0)
    bp.add_argument("--clock", action="store_true")
    bp.add_argument("--topics", nargs="+", default=[])
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    words = [a for a in argv if not a.startswith("-")]
    if not words:
        parser().print_help()
        return 0
    verb = words[0]
    if verb not in VERBS:
        return _unsupported(verb)
    if VERBS[verb] and (len(words) < 2 or words[1] not in VERBS[verb]):
        return _unsupported(" ".join(words[:2]))
    args = parser().parse_args(argv)
    if args.verb == "run":
        return run(args.package, args.executable, args.argv)
    if args.verb == "bag":
        if args.sub == "info":
            return bag_info(args.bag)
        return bag_play(args.bag, args.rate, args.clock, args.topics)
    with Session(float(os.environ.get("KITE_ROS2_SPIN_TIME", "2.0"))) as s:
        if args.verb == "node":
            return node_list(s)
        if args.verb == "topic":
            if args.sub == "list":
                return topic_list(s, args.show_types)
            if args.sub == "info":
                return topic_info(s, args.topic, args.verbose)
            if args.sub == "echo":
                return topic_echo(s, args.topic, args.once, args.field)
            return topic_hz(s, args.topic, args.window, args.duration)
        return {
            "list": lambda: param_list(s, args.node),
            "get": lambda: param_get(s, args.node, args.name),
            "set": lambda: param_set(s, args.node, args.name, args.value),
            "dump": lambda: param_dump(s, args.node),
        }[args.sub]()


def entry() -> int:
    """``main`` as a command: a closed pipe (``| head``) ends it quietly, Ctrl-C with 130."""
    try:
        return main()
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        return 130
    except Exception as exc:
        from rclpy.executors import ExternalShutdownException

        if isinstance(exc, ExternalShutdownException):  # SIGTERM
            return 0
        raise


if __name__ == "__main__":
    sys.exit(entry())
