"""Are two runs the same, message for message? The before/after check of a refactor.

    python -m kite_gu.apps.compare_runs A B [--ignore-topic T ...] [--ignore-key K ...]

``A`` and ``B`` are two bags (rosbag2 directories or ``.mcap`` files), two run directories (every
bag, ``*.json`` and ``*.csv`` under them, matched by relative path) or two single files.

- Bags: every topic's messages are compared as serialized bytes (CDR), as a multiset per topic
  (the recorder's interleaving of topics and publishers depends on the scheduler; the content of
  each message must not). Topic sets and message types must agree too.
- JSON files: compared as data, key by key; keys named with ``--ignore-key`` (default: those
  holding wall-clock measurements, :data:`WALL_KEYS`) are skipped at any depth.
- CSV and other files: compared byte for byte.

Prints one line per compared item and the first differences; exit 0 when everything compared is
identical, 1 when something differs or is missing on one side, 2 on a path it cannot read.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from collections import Counter
from pathlib import Path
from typing import Any

WALL_KEYS = (
    "wall_time",
    "wall_s",
    "real_time_factor",
    "rtf",
    "elapsed_s",
    "seconds",
    "generated",
    "created",
)
"""JSON keys that hold wall-clock measurements, not results of the run"""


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


def bag_digest(path: Path) -> dict[str, tuple[str, Counter]]:
    """``{topic: (message type, Counter of sha256 of each message's bytes)}``"""
    from mcap.reader import make_reader

    out: dict[str, tuple[str, Counter]] = {}
    try:
        with open(_mcap_file(path), "rb") as fh:
            for schema, channel, message in make_reader(fh).iter_messages(log_time_order=False):
                name = schema.name if schema is not None else ""
                entry = out.setdefault(channel.topic, (name, Counter()))
                entry[1][hashlib.sha256(message.data).digest()] += 1
    except Exception as exc:  # noqa: BLE001 (a broken file of any kind)
        raise Unreadable(f"{path}: cannot read the bag ({exc})") from exc
    return out


def compare_bags(a: Path, b: Path, ignore_topics: set[str]) -> list[str]:
    """The differences of two bags, one line each (empty when identical)."""
    da, db = bag_digest(a), bag_digest(b)
    diffs = []
    for topic in sorted(set(da) | set(db)):
        if topic in ignore_topics:
            continue
        if topic not in da or topic not in db:
            side = "B" if topic not in da else "A"
            diffs.append(f"{topic}: only in {side}")
            continue
        (ta, ca), (tb, cb) = da[topic], db[topic]
        if ta != tb:
            diffs.append(f"{topic}: type {ta} against {tb}")
        if ca != cb:
            na, nb = sum(ca.values()), sum(cb.values())
            only_a = sum((ca - cb).values())
            only_b = sum((cb - ca).values())
            diffs.append(
                f"{topic}: {na} against {nb} messages, {only_a} only in A, {only_b} only in B"
            )
    return diffs


def bag_summary(a: Path) -> str:
    d = bag_digest(a)
    return f"{len(d)} topics, {sum(sum(c.values()) for _, c in d.values())} messages"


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
            diffs = compare_bags(pa, pb, ignore_topics)
            what = f"bag, {bag_summary(pa)}"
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
        default=[],
        metavar="T",
        help="a topic not to compare (repeatable)",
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
        return compare(args.a, args.b, set(args.ignore_topic), keys)
    except Unreadable as exc:
        print(f"compare_runs: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
