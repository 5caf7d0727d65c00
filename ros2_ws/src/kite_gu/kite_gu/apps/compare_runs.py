"""Are two runs the same, message for message? The before/after check of a refactor.

    python -m kite_gu.apps.compare_runs A B [--ignore-topic T ...] [--ignore-key K ...]

``A`` and ``B`` are two bags (rosbag2 directories or ``.mcap`` files), two run directories (every
bag, ``*.json`` and ``*.csv`` under them, matched by relative path) or two single files.

- Bags: every message is decoded and compared by content (serialized again, so the padding
  bytes a writer leaves uninitialized do not count): stamped messages stamp by stamp up to the
  end both runs reached (a run goes on for a moment after its last cycle), unstamped ones as a
  multiset per topic (the recorder's interleaving of topics and publishers depends on the
  scheduler); a command's source tag ``<node>:<pid>`` counts without its pid. Topic sets and
  message types must agree too; the wall-clock topics
  (:data:`WALL_TOPICS`) are skipped unless ``--ignore-topic`` is given. A ground unit flown
  in a namespace is compared under the contract's names (``/gu2/gu/drums`` as ``/gu/drums``,
  :class:`kite_gu.analysis.rawbag.UnitNames`), so the same run in two namespaces is the same.
- JSON files: compared as data, key by key; keys named with ``--ignore-key`` (default: those
  holding wall-clock measurements, :data:`WALL_KEYS`) are skipped at any depth.
- CSV and other files: compared byte for byte.

Prints one line per compared item and the first differences; exit 0 when everything compared is
identical, 1 when something differs or is missing on one side, 2 on a path it cannot read.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import re
import sys
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

WALL_TOPICS = ("/rosout", "/parameter_events", "/diagnostics")
"""topics whose content is stamped or measured with the wall clock (log lines, parameter
events, the nodes' rates and latencies): not results of the run"""

WALL_KEYS = (
    "wall_time",
    "wall_s",
    "real_time_factor",
    "rtf",
    "elapsed_s",
    "seconds",
    "generated",
    "created",
    "control_latency",
    "bag",
    "sim_node",
    "sim_time",
    "samples",
)
"""JSON keys that hold wall-clock measurements, not results of the run: also ``sim_node`` (its
last ``/diagnostics``, sent on the wall clock), ``sim_time`` and ``samples`` (how long a graph
run went on after its last cycle until it was stopped; the cycles end where ``done`` begins)"""


class Unreadable(RuntimeError):
    """A path that is not a bag, JSON file or directory this tool can read."""


# ------------------------------------------------------------------------------------- bags
def _mcap_file(path: Path) -> Path:
    if path.is_file():
        return path
    files = sorted(path.glob("*.mcap"))
    if len(files) != 1:
        raise Unreadable(f"{path}: expected one .mcap file, found {len(files)}")
    return files[0]


@dataclass
class TopicDigest:
    """One topic of a bag: its type, and each message's content as canonical CDR bytes."""

    msgtype: str
    stamped: dict[int, list[bytes]] = field(default_factory=dict)
    """header (or /clock) stamp [ns] -> the messages of that stamp"""
    unstamped: Counter = field(default_factory=Counter)


def _stamp(msg: Any) -> int | None:
    st = getattr(getattr(msg, "header", None), "stamp", None)
    if st is None:
        st = getattr(msg, "clock", None)  # rosgraph_msgs/Clock
    return None if st is None else st.sec * 1_000_000_000 + st.nanosec


_PID_SOURCE = re.compile(r"^(.*):[0-9]+$")


def _normalized(msg: Any) -> Any:
    """The message with a command's source tag ``frame_id = "<node>:<pid>"`` (how sim_node
    tells a restarted node from the old one) made ``"<node>:PID"``: the process id is the
    run's, not the message's."""
    header = getattr(msg, "header", None)
    if header is not None and (m := _PID_SOURCE.match(header.frame_id)):
        return dataclasses.replace(
            msg, header=dataclasses.replace(header, frame_id=f"{m.group(1)}:PID")
        )
    return msg


def bag_digest(path: Path, ignore_topics: set[str]) -> dict[str, TopicDigest]:
    """Every topic's messages, decoded and serialized again: the bytes a writer leaves in CDR
    padding are not part of a message (rclpy leaves them uninitialized), its content is."""
    from mcap.reader import make_reader

    from kite_gu import bag as kbag
    from kite_gu.analysis.rawbag import UnitNames

    store = kbag.jazzy_typestore()
    out: dict[str, TopicDigest] = {}
    names = UnitNames()
    try:
        with open(_mcap_file(path), "rb") as fh:
            for schema, channel, message in make_reader(fh).iter_messages(log_time_order=False):
                topic = names.local(channel.topic)
                if topic is None or topic in ignore_topics:  # None: another unit's
                    continue
                name = schema.name if schema is not None else ""
                d = out.get(topic)
                if d is None:
                    kbag.ensure_type(name, store)
                    d = out[topic] = TopicDigest(name)
                msg = _normalized(store.deserialize_cdr(message.data, name))
                canon = bytes(store.serialize_cdr(msg, name))
                ns = _stamp(msg)
                if ns is None:
                    d.unstamped[canon] += 1
                else:
                    d.stamped.setdefault(ns, []).append(canon)
        names.check(path)
    except Unreadable:
        raise
    except Exception as exc:  # noqa: BLE001 (a broken file of any kind)
        raise Unreadable(f"{path}: cannot read the bag ({exc})") from exc
    return out


def _stamped_diffs(topic: str, a: dict[int, list[bytes]], b: dict[int, list[bytes]]) -> list[str]:
    """Stamped messages compared up to the end both runs reached (a run goes on for a moment
    after its last cycle, until its nodes are stopped)."""
    if not a or not b:
        return [] if not a and not b else [f"{topic}: stamped messages only in {'AB'[not a]}"]
    end = min(max(a), max(b))
    ka = {k for k in a if k <= end}
    kb = {k for k in b if k <= end}
    out = []
    if ka != kb:
        out.append(
            f"{topic}: {len(ka - kb)} stamps only in A, {len(kb - ka)} only in B "
            f"(up to t = {end / 1e9:.3f} s)"
        )
    differ = sorted(k for k in ka & kb if sorted(a[k]) != sorted(b[k]))
    if differ:
        out.append(
            f"{topic}: {len(differ)} of {len(ka & kb)} stamps differ in content, the first at "
            f"t = {differ[0] / 1e9:.3f} s"
        )
    return out


def compare_bags(a: Path, b: Path, ignore_topics: set[str]) -> tuple[list[str], str]:
    """The differences of two bags, one line each (empty when identical), and a summary."""
    da, db = bag_digest(a, ignore_topics), bag_digest(b, ignore_topics)
    diffs = []
    for topic in sorted(set(da) | set(db)):
        if topic not in da or topic not in db:
            diffs.append(f"{topic}: only in {'B' if topic not in da else 'A'}")
            continue
        ta, tb = da[topic], db[topic]
        if ta.msgtype != tb.msgtype:
            diffs.append(f"{topic}: type {ta.msgtype} against {tb.msgtype}")
        diffs += _stamped_diffs(topic, ta.stamped, tb.stamped)
        if ta.unstamped != tb.unstamped:
            na, nb = sum(ta.unstamped.values()), sum(tb.unstamped.values())
            only_a = sum((ta.unstamped - tb.unstamped).values())
            only_b = sum((tb.unstamped - ta.unstamped).values())
            diffs.append(
                f"{topic}: {na} against {nb} unstamped messages, {only_a} only in A, "
                f"{only_b} only in B"
            )
    n = sum(sum(map(len, d.stamped.values())) + sum(d.unstamped.values()) for d in da.values())
    return diffs, f"{len(da)} topics, {n} messages compared"


# ------------------------------------------------------------------------------------- JSON
def _json_diffs(x: Any, y: Any, where: str, ignore: set[str], out: list[str]) -> None:
    if len(out) >= 20:
        return
    if isinstance(x, dict) and isinstance(y, dict):
        for k in sorted(set(x) | set(y), key=str):
            if k in ignore:
                continue
            if k not in x or k not in y:
                out.append(f"{where}/{k}: only in {'B' if k not in x else 'A'}")
                continue
            _json_diffs(x[k], y[k], f"{where}/{k}", ignore, out)
    elif isinstance(x, list) and isinstance(y, list):
        if len(x) != len(y):
            out.append(f"{where}: {len(x)} against {len(y)} items")
        for i, (u, v) in enumerate(zip(x, y, strict=False)):
            _json_diffs(u, v, f"{where}[{i}]", ignore, out)
    elif x != y and not (x != x and y != y):  # NaN equals NaN here
        out.append(f"{where}: {x!r} against {y!r}")


def compare_json(a: Path, b: Path, ignore: set[str]) -> list[str]:
    try:
        x, y = json.loads(a.read_text()), json.loads(b.read_text())
    except (OSError, ValueError) as exc:
        raise Unreadable(f"cannot read {a} or {b} as JSON ({exc})") from exc
    out: list[str] = []
    _json_diffs(x, y, "", ignore, out)
    return out


# ------------------------------------------------------------------------------ directories
def _is_bag(p: Path) -> bool:
    return p.suffix == ".mcap" or (p.is_dir() and any(p.glob("*.mcap")))


def items(root: Path) -> dict[str, Path]:
    """Bags, JSON and CSV files under ``root`` by relative path (a bag directory is one item)."""
    if _is_bag(root) or root.is_file():
        return {".": root}
    found: dict[str, Path] = {}
    for p in sorted(root.rglob("*")):
        if any(_is_bag(q) for q in p.parents if q != root and root in q.parents):
            continue
        if (p.is_dir() and _is_bag(p)) or (p.is_file() and p.suffix in (".json", ".csv")):
            if p.suffix == ".mcap" and _is_bag(p.parent) and p.parent != root:
                continue
            found[str(p.relative_to(root))] = p
    return found


def compare(a: Path, b: Path, ignore_topics: set[str], ignore_keys: set[str]) -> int:
    for p in (a, b):
        if not p.exists():
            raise Unreadable(f"{p} does not exist")
    ia, ib = items(a), items(b)
    if not ia:
        raise Unreadable(f"{a}: no bag, JSON or CSV file")
    bad = 0
    for rel in sorted(set(ia) | set(ib)):
        if rel not in ia or rel not in ib:
            print(f"DIFF  {rel}: only in {'B' if rel not in ia else 'A'}")
            bad += 1
            continue
        pa, pb = ia[rel], ib[rel]
        if _is_bag(pa):
            diffs, summary = compare_bags(pa, pb, ignore_topics)
            what = f"bag, {summary}"
        elif pa.suffix == ".json":
            diffs = compare_json(pa, pb, ignore_keys)
            what = "JSON"
        else:
            same = pa.read_bytes() == pb.read_bytes()
            diffs = [] if same else ["the bytes differ"]
            what = f"{pa.stat().st_size} bytes"
        print(f"{'same' if not diffs else 'DIFF'}  {rel} ({what})")
        for d in diffs[:20]:
            print(f"        {d}")
        bad += bool(diffs)
    print(f"compare_runs: {len(set(ia) | set(ib)) - bad} identical, {bad} differ")
    return 0 if bad == 0 else 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="compare_runs",
        description=__doc__.split("\n")[0],
        epilog="Exit 0: identical; 1: something differs or is missing; 2: unreadable input.",
    )
    ap.add_argument("a", type=Path, help="bag, file or run directory (before)")
    ap.add_argument("b", type=Path, help="the same after")
    ap.add_argument(
        "--ignore-topic",
        action="append",
        default=None,
        metavar="T",
        help=f"a topic not to compare (repeatable; default: {', '.join(WALL_TOPICS)})",
    )
    ap.add_argument(
        "--ignore-key",
        action="append",
        default=None,
        metavar="K",
        help=f"a JSON key not to compare (repeatable; default: {', '.join(WALL_KEYS)})",
    )
    args = ap.parse_args(argv)
    keys = set(WALL_KEYS if args.ignore_key is None else args.ignore_key)
    try:
        topics = set(WALL_TOPICS if args.ignore_topic is None else args.ignore_topic)
        return compare(args.a, args.b, topics, keys)
    except Unreadable as exc:
        print(f"compare_runs: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
