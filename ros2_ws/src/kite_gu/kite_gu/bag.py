"""Bag helpers shared by the recorder, the replay and the analysis scripts.

A bag is a rosbag2 directory (``<dir>/<dir>.mcap`` + ``metadata.yaml``) as written by
``recorder_node`` (rosbags ``Writer``, MCAP storage), or a bare ``.mcap`` file. Reading goes
through :class:`rosbags.highlevel.AnyReader` (about 500 k msg/s), which needs the summary at the
end of the MCAP file and, for a directory, ``metadata.yaml``: both are missing when the recorder
was killed (SIGKILL, power loss). :func:`recover` rebuilds a complete bag from such a file.

Command line::

    python -m kite_gu.bag info BAG         # per-topic counts and types, start, duration
    python -m kite_gu.bag recover BAG      # rebuild BAG_recovered from a truncated bag

This module does not import rclpy: it runs wherever rosbags and mcap are installed.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

__all__ = [
    "BagError",
    "RecoverResult",
    "bag_info",
    "ensure_type",
    "find_mcap",
    "jazzy_typestore",
    "joint_state_arrays",
    "open_bag",
    "read_bag",
    "recover",
    "topic_counts",
]


class BagError(RuntimeError):
    """A bag cannot be opened or read; the message says why and what to do."""


# ----------------------------------------------------------------------------------- typestore
@lru_cache(maxsize=1)
def jazzy_typestore():
    """The ROS 2 Jazzy typestore of rosbags (standard message types), shared and extended by
    :func:`ensure_type`."""
    return get_typestore(Stores.ROS2_JAZZY)


_BUILTINS = {
    "bool",
    "byte",
    "char",
    "float32",
    "float64",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "int64",
    "uint64",
    "string",
    "wstring",
}


def _share_dirs() -> list[Path]:
    dirs = []
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            dirs.append(Path(prefix) / "share")
    if sys.prefix:
        dirs.append(Path(sys.prefix) / "share")
    return dirs


def _msg_dependencies(text: str, pkg: str) -> list[str]:
    """Full names (``pkg/msg/Type``) of the non-builtin field types of a ``.msg`` text."""
    deps = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        if line.startswith("==="):  # a concatenated definition: stop at the first separator
            break
        token = line.split()[0]  # constants (``uint8 A=1``) have builtin types
        base = re.sub(r"\[.*\]$", "", token)
        base = base.split("<=", 1)[0]
        if base in _BUILTINS:
            continue
        if base == "Header":
            deps.append("std_msgs/msg/Header")
        elif "/" in base:
            p, name = base.split("/", 1)
            deps.append(f"{p}/msg/{name.split('/')[-1]}")
        else:
            deps.append(f"{pkg}/msg/{base}")
    return deps


def ensure_type(msgtype: str, typestore=None) -> None:
    """Make sure ``msgtype`` (``pkg/msg/Type``) is known to the typestore.

    Types of the Jazzy store are there already; other message types are loaded, with their
    dependencies, from the installed ``share/<pkg>/msg/<Type>.msg`` files of the ament prefixes.

    Raises
    ------
    BagError
        the type is neither in the store nor installed as a ``.msg`` file
    """
    from rosbags.typesys import get_types_from_msg

    ts = typestore if typestore is not None else jazzy_typestore()
    todo = [msgtype]
    found: dict[str, Any] = {}
    while todo:
        name = todo.pop()
        if name in ts.fielddefs or name in found:
            continue
        parts = name.split("/")
        if len(parts) != 3 or parts[1] != "msg":
            raise BagError(f"type {name!r} is not a message type (pkg/msg/Type)")
        pkg, _, typ = parts
        for share in _share_dirs():
            f = share / pkg / "msg" / f"{typ}.msg"
            if f.is_file():
                text = f.read_text()
                found.update(get_types_from_msg(text, name))
                todo.extend(_msg_dependencies(text, pkg))
                break
        else:
            raise BagError(
                f"message type {name!r} is unknown: not in the ROS 2 Jazzy typestore and no "
                f"installed share/{pkg}/msg/{typ}.msg"
            )
    if found:
        ts.register(found)


# ------------------------------------------------------------------------------------ reading
def find_mcap(path: str | Path) -> Path:
    """The ``.mcap`` file of a bag directory (or ``path`` itself when it is a file)."""
    p = Path(path)
    if p.is_file():
        return p
    if not p.is_dir():
        raise BagError(f"bag {p} does not exist")
    own = p / f"{p.name}.mcap"
    if own.is_file():
        return own
    files = sorted(p.glob("*.mcap"))
    if len(files) != 1:
        raise BagError(f"bag {p}: expected one .mcap file, found {len(files)}")
    return files[0]


@contextmanager
def open_bag(path: str | Path) -> Iterator[AnyReader]:
    """``with open_bag(path) as reader``: an opened :class:`AnyReader` on the bag.

    Raises
    ------
    BagError
        the path does not exist, is not a bag, or the bag is incomplete or corrupt (the message
        suggests ``python -m kite_gu.bag recover`` for a bag whose recorder was killed)
    """
    p = Path(path)
    if not p.exists():
        raise BagError(f"bag {p} does not exist")
    if p.is_dir() and not (p / "metadata.yaml").exists():
        hint = ""
        if list(p.glob("*.mcap")):
            hint = (
                f" (its recorder was probably killed: rebuild it with "
                f"`python -m kite_gu.bag recover {p}`)"
            )
        raise BagError(f"bag {p} has no metadata.yaml{hint}")
    reader = AnyReader([p], default_typestore=jazzy_typestore())
    try:
        reader.open()
    except Exception as exc:  # noqa: BLE001 - rosbags raises several kinds
        raise BagError(
            f"cannot read bag {p}: {str(exc).rstrip('.')}. If its recorder was killed, "
            f"rebuild it with "
            f"`python -m kite_gu.bag recover {p}`"
        ) from None
    try:
        yield reader
    finally:
        reader.close()


def _select(reader: AnyReader, topics: Iterable[str] | None) -> list:
    if topics is None:
        return list(reader.connections)
    wanted = set(topics)
    have = {c.topic for c in reader.connections}
    if missing := sorted(wanted - have):
        raise BagError(f"topics not in the bag: {', '.join(missing)} (bag has {sorted(have)})")
    return [c for c in reader.connections if c.topic in wanted]


def message_class(msgtype: str):
    """The Python (rclpy) class of ``pkg/msg/Type``."""
    import importlib

    pkg, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def decode(reader: AnyReader, msgtype: str, raw: bytes) -> Any:
    """One message of a bag, decoded by rosbags; where rosbags 0.11 refuses it (a JointState
    with an empty array that Fast DDS padded: "CDR message size mismatch") by rclpy's own CDR
    decoder, imported only then. Both give the ROS message's field names."""
    try:
        return reader.deserialize(raw, msgtype)
    except Exception:  # noqa: BLE001 - rosbags raises several kinds
        from rclpy.serialization import deserialize_message

        return deserialize_message(bytes(raw), message_class(msgtype))


def read_bag(
    path: str | Path, topics: Iterable[str] | None = None
) -> dict[str, list[tuple[int, Any]]]:
    """All messages of the bag, decoded, per topic in log-time order.

    Parameters
    ----------
    path : str or Path
        bag directory or ``.mcap`` file
    topics : iterable of str, optional
        topics to read (default: all); a topic not in the bag raises :class:`BagError`

    Returns
    -------
    dict
        ``topic -> [(log_time_ns, msg), ...]``; messages have the fields of the ROS message
        (``msg.header.stamp.sec``, ``msg.position``): rosbags dataclasses, or rclpy messages
        where rosbags cannot decode one (:func:`decode`)
    """
    out: dict[str, list[tuple[int, Any]]] = {}
    with open_bag(path) as reader:
        conns = _select(reader, topics)
        for c in conns:
            out.setdefault(c.topic, [])
        for conn, t, raw in reader.messages(connections=conns):
            out[conn.topic].append((t, decode(reader, conn.msgtype, raw)))
    return out


def topic_counts(path: str | Path) -> dict[str, int]:
    """Messages per topic (from the bag's metadata; topics without messages count 0)."""
    with open_bag(path) as reader:
        counts: dict[str, int] = {}
        for c in reader.connections:
            counts[c.topic] = counts.get(c.topic, 0) + c.msgcount
    return counts


def bag_info(path: str | Path) -> dict[str, Any]:
    """Summary of a bag: ``topics`` (``name -> {"type", "count"}``), ``messages``,
    ``start_ns``, ``end_ns`` and ``duration_s`` (of the log times)."""
    with open_bag(path) as reader:
        topics: dict[str, dict[str, Any]] = {}
        for c in reader.connections:
            d = topics.setdefault(c.topic, {"type": c.msgtype, "count": 0})
            d["count"] += c.msgcount
        n = reader.message_count
        start = reader.start_time if n else 0
        end = reader.end_time if n else 0
    return {
        "path": str(path),
        "topics": dict(sorted(topics.items())),
        "messages": n,
        "start_ns": start,
        "end_ns": end,
        "duration_s": max(0, end - start) * 1e-9,
    }


def joint_state_arrays(path: str | Path, topic: str) -> dict[str, Any]:
    """A ``sensor_msgs/JointState`` topic as numpy arrays.

    Returns
    -------
    dict
        ``log_time`` and ``stamp`` [s] (shape ``(n,)``), ``names`` (of the first message) and
        ``position``, ``velocity``, ``effort`` of shape ``(n, len(names))`` (NaN where a message
        has fewer values)
    """
    import numpy as np

    msgs = read_bag(path, [topic])[topic]
    n = len(msgs)
    names = tuple(msgs[0][1].name) if msgs else ()
    k = len(names)
    out: dict[str, Any] = {
        "log_time": np.array([t for t, _ in msgs], dtype=np.int64) * 1e-9,
        "stamp": np.array(
            [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for _, m in msgs], dtype=float
        ),
        "names": names,
    }
    for key in ("position", "velocity", "effort"):
        a = np.full((n, k), np.nan)
        for i, (_, m) in enumerate(msgs):
            v = np.asarray(getattr(m, key), dtype=float)[:k]
            a[i, : len(v)] = v
        out[key] = a
    return out


# ----------------------------------------------------------------------------------- recovery
@dataclass
class RecoverResult:
    """What :func:`recover` rebuilt."""

    output: Path
    messages: int
    counts: dict[str, int] = field(default_factory=dict)
    chunks: int = 0
    complete: bool = False  # the input had its footer (nothing was lost)
    stop_reason: str = ""  # why reading stopped early (truncated tail), else ""


def _default_output(path: Path) -> Path:
    base = path.with_suffix("") if path.is_file() else path
    return base.parent / f"{base.name}_recovered"


def recover(path: str | Path, output: str | Path | None = None) -> RecoverResult:
    """Rebuild a complete bag from one whose recorder was killed.

    The MCAP file of such a bag has no summary and no footer (and the directory has no
    ``metadata.yaml``), and its last chunk may be cut off. The file is read front to back with
    ``mcap``'s non-seeking :class:`~mcap.stream_reader.StreamReader`: every complete chunk is
    decoded (schemas, channels and messages), reading stops at the first incomplete or damaged
    record. The messages are written, in file order, into a new bag directory with the schemas,
    channels and offered QoS of the original and a ``metadata.yaml``.

    Parameters
    ----------
    path : str or Path
        the bag directory (or its ``.mcap`` file)
    output : str or Path, optional
        the new bag directory (default ``<path>_recovered``); it must not exist

    Returns
    -------
    RecoverResult
    """
    from mcap.records import Channel, Chunk, Footer, Message, Schema
    from mcap.stream_reader import StreamReader, breakup_chunk
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.metadata import parse_qos
    from rosbags.typesys import get_types_from_idl, get_types_from_msg

    path = Path(path)
    mcap_file = find_mcap(path)
    out = Path(output) if output is not None else _default_output(path)
    if out.exists():
        raise BagError(f"output {out} exists already; remove it or pass another output")
    if not out.parent.is_dir():
        raise BagError(f"parent directory {out.parent} of the output does not exist")

    schemas: dict[int, Any] = {}
    channels: dict[int, Any] = {}
    conns: dict[int, Any] = {}
    counts: dict[str, int] = {}
    result = RecoverResult(output=out, messages=0)
    typestore = get_typestore(Stores.EMPTY)
    writer = Writer(out, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()

    def connection(channel_id: int):
        ch = channels[channel_id]
        sc = schemas[ch.schema_id]
        name = sc.name
        text = sc.data.decode()
        if name not in typestore.fielddefs:
            if sc.encoding == "ros2idl":
                sep = "=" * 80 + "\n"
                parts = text.split(sep)[1:] if text.startswith(sep + "IDL: ") else [text]
                for part in parts:
                    typestore.register(get_types_from_idl(part.split("\n", 1)[-1]))
            else:
                typestore.register(get_types_from_msg(text, name))
        qos = ch.metadata.get("offered_qos_profiles", "")
        conn = writer.add_connection(
            ch.topic,
            name,
            msgdef=text,
            rihs01=typestore.hash_rihs01(name),
            serialization_format=ch.message_encoding,
            offered_qos_profiles=parse_qos(qos) if qos else (),
        )
        counts.setdefault(ch.topic, 0)
        return conn

    def handle(rec) -> None:
        if isinstance(rec, Schema):
            schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
        elif isinstance(rec, Message):
            conn = conns.get(rec.channel_id)
            if conn is None:
                conn = conns[rec.channel_id] = connection(rec.channel_id)
            writer.write(conn, rec.log_time, rec.data)
            counts[conn.topic] += 1
            result.messages += 1

    try:
        with open(mcap_file, "rb") as f:
            reader = StreamReader(f, emit_chunks=True, record_size_limit=2**32)
            try:
                for rec in reader.records:
                    if isinstance(rec, Chunk):
                        # decode the whole chunk first: a damaged chunk adds nothing
                        inner = list(breakup_chunk(rec, validate_crc=False))
                        for r in inner:
                            handle(r)
                        result.chunks += 1
                    elif isinstance(rec, Footer):
                        result.complete = True
                    else:
                        handle(rec)
            except Exception as exc:  # noqa: BLE001 - truncated or damaged tail
                detail = str(exc) or "the file ends inside a record (truncated)"
                result.stop_reason = (
                    f"stopped at byte {f.tell()} of {mcap_file.stat().st_size}: "
                    f"{type(exc).__name__}: {detail}"
                )
        for ch_id in channels:  # channels without messages keep their topic in the bag
            if ch_id not in conns and channels[ch_id].schema_id in schemas:
                conns[ch_id] = connection(ch_id)
    except BaseException:
        writer.close()
        raise
    writer.close()
    result.counts = counts
    return result


# ---------------------------------------------------------------------------------------- CLI
def _print_info(path: str) -> None:
    info = bag_info(path)
    width = max([len(t) for t in info["topics"]] + [5])
    print(f"bag:       {info['path']}")
    print(f"messages:  {info['messages']}")
    print(f"start:     {info['start_ns'] * 1e-9:.9f} s")
    print(f"duration:  {info['duration_s']:.3f} s")
    print(f"{'topic':<{width}}  {'count':>9}  type")
    for topic, d in info["topics"].items():
        print(f"{topic:<{width}}  {d['count']:>9}  {d['type']}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m kite_gu.bag", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p_info = sub.add_parser("info", help="per-topic counts, types, start and duration")
    p_info.add_argument("bag")
    p_rec = sub.add_parser("recover", help="rebuild a complete bag from a truncated one")
    p_rec.add_argument("bag")
    p_rec.add_argument("-o", "--output", help="new bag directory (default BAG_recovered)")
    args = ap.parse_args(argv)
    try:
        if args.cmd == "info":
            _print_info(args.bag)
        else:
            res = recover(args.bag, args.output)
            state = "complete input" if res.complete else "truncated input"
            print(
                f"recovered {res.messages} messages from {res.chunks} chunks ({state}) "
                f"into {res.output}"
            )
            if res.stop_reason:
                print(f"  {res.stop_reason}")
            for topic, n in sorted(res.counts.items()):
                print(f"  {topic}: {n}")
    except BagError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
