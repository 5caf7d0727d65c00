"""The messages of a bag as raw bytes, and fast readers of the layouts the nodes publish.

Decoding every message with rosbags costs about 20 us each; a ten-cycle bag has about 1.7
million messages. The analysis therefore keeps the serialized bytes of the topics it needs and
reads the fields straight from them with numpy: the messages of a topic that have one size and
one ``frame_id`` length have every field at the same offsets (:func:`read_joints`,
:func:`read_vectors`). A message of another layout is decoded in full
(:func:`kite_gu.bag.decode`: rosbags, then rclpy's CDR decoder).

The MCAP file is scanned record by record (:func:`scan_mcap`), which also reads a file whose
recorder was killed (no summary, no footer, the last chunk cut short): every complete chunk is
read, reading stops at the first incomplete record, and :attr:`RawBag.truncated` says what
happened. A rosbag2 directory of another storage is read with :func:`kite_gu.bag.open_bag`.

A bag of a ground unit flown in a namespace (``full_cycle.sh --namespace /gu2``: ``/gu2/gu/
drums``, ``/gu2/clock``, ...) is read under the contract's names (``/gu/drums``, ``/clock``):
:class:`UnitNames` takes the unit's namespace off, the one given or the one the bag's unit
topics are under; a bag with the topics of several units needs the namespace named.
"""

from __future__ import annotations

import mmap
import struct
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from kite_gu import bag as kbag
from kite_gu.ros import interface as itf

MCAP_MAGIC = b"\x89MCAP0\r\n"
_OP_HEADER, _OP_FOOTER, _OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK = 1, 2, 3, 4, 5, 6
_OP_DATA_END = 0x0F
_U16 = struct.Struct("<H")
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
_MSG_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time
_CHUNK_HEAD = struct.Struct("<QQQI")  # start, end, uncompressed size, crc
CDR_LE = b"\x00\x01"


class NotABagError(kbag.BagError):
    """The path is not a bag at all (no MCAP file, or a file that is not MCAP)."""


@dataclass
class RawBag:
    """Serialized messages of the selected topics of a bag."""

    path: Path
    topics: dict[str, str]
    """every topic of the bag and its message type"""
    counts: dict[str, int]
    """messages per topic (of the whole bag, or of what a scan could read)"""
    messages: dict[str, list[tuple[int, bytes]]] = field(default_factory=dict)
    """selected topic -> ``[(log_time_ns, data), ...]`` in file order"""
    truncated: str = ""
    """``""`` for a complete bag, else why it was scanned and where reading stopped"""
    namespace: str = "/"
    """the namespace of the ground unit read (its topics are named without it here)"""


class UnitNames:
    """Bag topic -> the contract's name, for the ground unit under ``namespace`` (None: the
    namespace the bag's unit topics are under, :func:`kite_gu.ros.interface.unit_namespace`).
    Topics of another unit are ``None`` (left out: a root unit's ``/gu/drums`` would read as
    the chosen one's); :meth:`check` raises when the namespace was left to find and the bag
    holds several units."""

    def __init__(self, namespace: str | None = None):
        self.given = namespace is not None
        self.namespace = namespace
        self.seen: set[str] = set()

    def local(self, topic: str) -> str | None:
        ns = itf.unit_namespace(topic)
        if ns is None:
            return topic
        self.seen.add(ns)
        if self.namespace is None:
            self.namespace = ns
        return itf.local_name(topic, ns) if ns == self.namespace else None

    def check(self, path: Path) -> str:
        """The unit's namespace (``/`` if the bag has no unit topic), or
        :class:`kite_gu.bag.BagError` if it was to be found and is not one."""
        if not self.given and len(self.seen) > 1:
            raise kbag.BagError(
                f"{path} holds the topics of {len(self.seen)} ground units "
                f"({', '.join(sorted(self.seen))}): name the one to read (namespace)"
            )
        return self.namespace or "/"


# --------------------------------------------------------------------------------- reading
def _mcap_of(path: Path) -> Path:
    """The MCAP file of ``path``, or :class:`NotABagError` saying why there is none."""
    if path.is_dir():
        files = sorted(path.glob("*.mcap"))
        own = path / f"{path.name}.mcap"
        if own.is_file():
            return own
        if len(files) == 1:
            return files[0]
        if not files:
            raise NotABagError(f"{path} is not a bag: a directory without metadata.yaml or .mcap")
        raise NotABagError(f"{path}: expected one .mcap file, found {len(files)}")
    with open(path, "rb") as fh:
        head = fh.read(len(MCAP_MAGIC))
    if head != MCAP_MAGIC:
        raise NotABagError(
            f"{path} is not a bag: not a rosbag2 directory and not an MCAP file "
            f"(it starts with {head[:8]!r}, an MCAP file with {MCAP_MAGIC!r})"
        )
    return path


def read_raw(
    path: str | Path,
    choose: Callable[[set[str]], Iterable[str]],
    candidates: Iterable[str],
    allow_truncated: bool = True,
    namespace: str | None = None,
) -> RawBag:
    """Serialized messages of the topics ``choose(topics in the bag)`` selects.

    The MCAP file is scanned record by record (:func:`scan_mcap`, about ten times faster than
    iterating :class:`rosbags.highlevel.AnyReader`, which parses every record of every chunk);
    a rosbag2 directory of another storage (no ``.mcap``) is read with
    :func:`kite_gu.bag.open_bag`.

    Parameters
    ----------
    path : str or Path
        bag directory or ``.mcap`` file
    choose : callable
        the topics to read, given the set of topics the bag has
    candidates : iterable of str
        every topic ``choose`` may select (what the scan keeps before it knows every topic)
    allow_truncated : bool
        analyse what a truncated file holds (default); else raise :class:`kite_gu.bag.BagError`
    namespace : str, optional
        the namespace of the ground unit to read (default: the one the bag's unit topics are
        under, see :class:`UnitNames`); the topics are given without it

    Raises
    ------
    NotABagError
        the path does not exist or is no bag
    kite_gu.bag.BagError
        the bag cannot be read, or is truncated and ``allow_truncated`` is false
    """
    p = Path(path)
    if not p.exists():
        raise NotABagError(f"{p} does not exist")
    if p.is_dir() and not list(p.glob("*.mcap")) and (p / "metadata.yaml").is_file():
        return _read_with_rosbags(p, choose, UnitNames(namespace))
    mcap_file = _mcap_of(p)
    raw = scan_mcap(mcap_file, set(candidates), choose, UnitNames(namespace))
    chosen = set(choose(set(raw.topics)))
    raw.messages = {t: m for t, m in raw.messages.items() if t in chosen}
    raw.path = p
    if raw.truncated:
        hint = (
            f"{p} is truncated (its recorder was probably killed; "
            f"`python -m kite_gu.bag recover {p}` rebuilds a complete bag): {raw.truncated}"
        )
        if not allow_truncated:
            raise kbag.BagError(hint)
        raw.truncated = hint
    return raw


def _read_with_rosbags(
    p: Path, choose: Callable[[set[str]], Iterable[str]], names: UnitNames
) -> RawBag:
    with kbag.open_bag(p) as reader:
        local = {c.topic: names.local(c.topic) for c in reader.connections}
        namespace = names.check(p)
        own = [c for c in reader.connections if local[c.topic] is not None]
        topics = {local[c.topic]: c.msgtype for c in own}
        counts: dict[str, int] = {}
        for c in own:
            counts[local[c.topic]] = counts.get(local[c.topic], 0) + c.msgcount
        wanted = set(choose(set(topics)))
        conns = [c for c in own if local[c.topic] in wanted]
        out: dict[str, list[tuple[int, bytes]]] = {t: [] for t in wanted if t in topics}
        for conn, t, raw in reader.messages(connections=conns):
            out[local[conn.topic]].append((t, bytes(raw)))
    return RawBag(p, topics, counts, out, namespace=namespace)


def _decompressor(name: str) -> Callable[[bytes, int], bytes]:
    if name == "":
        return lambda data, _n: data
    if name == "zstd":
        try:
            from compression import zstd  # Python >= 3.14
        except ImportError:
            try:
                from backports import zstd
            except ImportError:
                import zstandard as zstd
        return lambda data, _n: zstd.decompress(bytes(data))
    if name == "lz4":
        import lz4.frame

        return lambda data, _n: lz4.frame.decompress(bytes(data))
    raise kbag.BagError(f"unsupported MCAP chunk compression {name!r}")


def _string(buf, at: int) -> tuple[str, int]:
    (n,) = _U32.unpack_from(buf, at)
    return bytes(buf[at + 4 : at + 4 + n]).decode(), at + 4 + n


def scan_mcap(
    path: str | Path,
    topics: set[str],
    choose: Callable[[set[str]], Iterable[str]] | None = None,
    names: UnitNames | None = None,
) -> RawBag:
    """Read an MCAP file front to back without its summary, keeping the messages of ``topics``.

    Topics are named by ``names`` (default: the unit's namespace found and taken off).

    With ``choose``, only the topics of ``topics & choose(topics seen so far)`` are kept (the
    choice is made again at each new channel). Every complete record is read (chunks
    decompressed: zstd, lz4 or none); reading stops at the
    first record that runs past the end of the file or cannot be decoded. The result's
    ``truncated`` is ``""`` when the footer was reached, else where and why reading stopped.

    Raises
    ------
    NotABagError
        the file does not start with the MCAP magic
    """
    path = Path(path)
    names = names or UnitNames()
    local = names.local
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, int]] = {}
    counts: dict[str, int] = {}
    out: dict[str, list[tuple[int, bytes]]] = {}
    keep: dict[int, list | None] = {}
    chunks = 0
    footer = False
    stop = ""

    per_channel: dict[int, int] = {}

    def records(buf, pos: int, end: int) -> None:
        u64, u16 = _U64.unpack_from, _U16.unpack_from
        get, count = keep.get, per_channel.get
        while pos < end:
            op = buf[pos]
            a = pos + 9
            b = a + u64(buf, pos + 1)[0]
            if b > end:
                raise ValueError(f"record (opcode {op:#04x}) runs past the end of its container")
            if op == _OP_MESSAGE:
                ch = u16(buf, a)[0]
                lst = get(ch)
                if lst is not None:
                    lst.append((u64(buf, a + 6)[0], buf[a + 22 : b]))
                per_channel[ch] = count(ch, 0) + 1
            elif op == _OP_SCHEMA:
                (sid,) = _U16.unpack_from(buf, a)
                schemas[sid], _ = _string(buf, a + 2)
            elif op == _OP_CHANNEL:
                cid, sid = struct.unpack_from("<HH", buf, a)
                topic, _ = _string(buf, a + 4)
                topic = local(topic)
                if topic is None:  # another unit's
                    pos = b
                    continue
                channels[cid] = (topic, sid)
                if choose is not None:
                    # what to keep depends on the topics seen so far (e.g. no sensor topics
                    # once the truth is there): drop what is no longer chosen
                    seen = {t for t, _ in channels.values()}
                    wanted = topics & set(choose(seen))
                    for k in [k for k, (t, _) in channels.items() if t not in wanted]:
                        keep.pop(k, None)
                        out.pop(channels[k][0], None)
                    for k, (t, _) in channels.items():
                        if t in wanted and k not in keep:
                            keep[k] = out.setdefault(t, [])
                elif topic in topics:
                    keep[cid] = out.setdefault(topic, [])
            pos = b

    with open(path, "rb") as fh:
        size = fh.seek(0, 2)
        if size < len(MCAP_MAGIC):
            raise NotABagError(f"{path} is not a bag: {size} bytes, too short for MCAP")
        buf = mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)
        try:
            if buf[: len(MCAP_MAGIC)] != MCAP_MAGIC:
                raise NotABagError(f"{path} is not a bag: not an MCAP file")
            pos = len(MCAP_MAGIC)
            while pos < size:
                if pos + 9 > size:
                    stop = f"the file ends inside a record header at byte {pos}"
                    break
                op = buf[pos]
                (length,) = _U64.unpack_from(buf, pos + 1)
                a, b = pos + 9, pos + 9 + length
                if b > size:
                    stop = (
                        f"the record at byte {pos} (opcode {op:#04x}, {length} bytes) runs past "
                        f"the end of the file ({size} bytes)"
                    )
                    break
                try:
                    if op == _OP_CHUNK:
                        _s, _e, usize, _crc = _CHUNK_HEAD.unpack_from(buf, a)
                        comp, q = _string(buf, a + _CHUNK_HEAD.size)
                        (rlen,) = _U64.unpack_from(buf, q)
                        data = _decompressor(comp)(buf[q + 8 : q + 8 + rlen], usize)
                        records(data, 0, len(data))
                        chunks += 1
                    elif op in (_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE):
                        records(buf, pos, b)
                    elif op == _OP_FOOTER:
                        footer = True
                        break
                except (ValueError, struct.error, UnicodeDecodeError, kbag.BagError) as exc:
                    stop = f"the record at byte {pos} is damaged ({exc})"
                    break
                except Exception as exc:  # noqa: BLE001 - decompressors raise their own kinds
                    stop = f"the chunk at byte {pos} cannot be decompressed ({exc})"
                    break
                pos = b
            else:
                stop = "the file ends after its last complete record, without a footer"
        finally:
            buf.close()
    for cid, k in per_channel.items():
        if cid in channels:
            topic = channels[cid][0]
            counts[topic] = counts.get(topic, 0) + k
    for topic, _ in channels.values():
        counts.setdefault(topic, 0)
    n = sum(counts.values())
    state = "" if footer else f"read {n} messages from {chunks} complete chunks; {stop}"
    topic_types = {topic: schemas.get(sid, "") for topic, sid in channels.values()}
    namespace = names.check(path)
    return RawBag(path, topic_types, counts, out, truncated=state, namespace=namespace)


# ---------------------------------------------------------------------------------- layouts
class _Store:
    """Adapter giving :func:`kite_gu.bag.decode` a ``deserialize`` without an open reader."""

    def deserialize(self, raw: bytes, msgtype: str) -> Any:
        kbag.ensure_type(msgtype)
        return kbag.jazzy_typestore().deserialize_cdr(bytes(raw), msgtype)


def decode(msgtype: str, raw: bytes) -> Any:
    """One message decoded in full (rosbags, else rclpy: :func:`kite_gu.bag.decode`)."""
    return kbag.decode(_Store(), msgtype, raw)


@dataclass
class Joints:
    """A ``sensor_msgs/JointState`` topic as arrays (messages of other joint names skipped)."""

    stamp_ns: np.ndarray
    log_ns: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    frame_id: list[str]
    skipped: int = 0


def _groups(msgs: list[tuple[int, bytes]]):
    """``(indices, rows, frame_id length)`` of the messages by size and ``frame_id`` length,
    ``rows`` their bytes as a ``uint8`` matrix: within a group, messages of one type and the
    same joint names have every field at the same offset. Messages shorter than a header
    come with ``rows`` ``None``."""
    datas = [d for _, d in msgs]
    sizes = np.fromiter(map(len, datas), dtype=np.int64, count=len(datas))
    for size in np.unique(sizes).tolist():
        idx = np.flatnonzero(sizes == size)
        if size < 16:
            yield idx, None, -1
            continue
        m = np.frombuffer(b"".join([datas[i] for i in idx.tolist()]), dtype=np.uint8)
        m = m.reshape(idx.size, size)
        flen = _column(m, 12, "<u4")[:, 0]
        lengths = np.unique(flen).tolist()
        if len(lengths) == 1:  # the usual case: no copy
            yield idx, m, int(lengths[0])
            continue
        for f in lengths:
            sel = flen == f
            yield idx[sel], m[sel], int(f)


def _column(m: np.ndarray, at: int, dtype: str, k: int = 1) -> np.ndarray:
    size = np.dtype(dtype).itemsize
    return np.ascontiguousarray(m[:, at : at + size * k]).view(dtype).reshape(m.shape[0], k)


def _joint_layout(data: bytes, names: tuple[str, ...]):
    """``(structure, offsets)`` of a CDR JointState with ``names``: the byte positions that
    must equal this message's in every message of the same layout (encapsulation, the NUL of
    ``frame_id``, names, array counts) and ``(offset, count)`` of position, velocity, effort;
    ``None`` if the message has other names or is not little-endian CDR."""
    if data[:2] != CDR_LE or len(data) < 16:
        return None
    (n,) = _U32.unpack_from(data, 12)
    p = 12 + n
    fixed = [0, 1, 4 + p - 1]
    p = (p + 3) & ~3
    start = p
    if 4 + p + 4 > len(data) or _U32.unpack_from(data, 4 + p)[0] != len(names):
        return None
    p += 4
    for name in names:
        p = (p + 3) & ~3
        raw = name.encode() + b"\0"
        if 4 + p + 4 + len(raw) > len(data) or _U32.unpack_from(data, 4 + p)[0] != len(raw):
            return None
        if data[4 + p + 4 : 4 + p + 4 + len(raw)] != raw:
            return None
        p += 4 + len(raw)
    fixed += range(4 + start, 4 + p)
    offsets = []
    for _ in range(3):
        p = (p + 3) & ~3
        if 4 + p + 4 > len(data):
            return None
        (count,) = _U32.unpack_from(data, 4 + p)
        fixed += range(4 + p, 4 + p + 4)
        p += 4
        if count:
            p = (p + 7) & ~7
            offsets.append((4 + p, count))
            p += 8 * count
        else:
            offsets.append((0, 0))
    if 4 + p > len(data):
        return None
    return np.array(fixed), offsets


def read_joints(msgs: list[tuple[int, bytes]], names: tuple[str, ...]) -> Joints:
    """The messages of a JointState topic with joint ``names``, as arrays of ``len(names)``
    columns (NaN where a message has fewer values, e.g. an empty velocity).

    Messages of one size and ``frame_id`` length are read together with numpy at the offsets
    of the first one, after checking that their structure bytes (names, counts) are that
    message's; the others are decoded in full (:func:`decode`)."""
    k = len(names)
    n = len(msgs)
    stamp = np.zeros(n, dtype=np.int64)
    arrays = [np.full((n, k), np.nan) for _ in range(3)]
    frames = np.full(n, "", dtype=object)
    good = np.zeros(n, dtype=bool)
    slow: list[int] = []
    for idx, m, flen in _groups(msgs):
        first = msgs[int(idx[0])][1]
        layout = _joint_layout(first, names) if m is not None and flen >= 1 else None
        if layout is None:
            slow += idx.tolist()
            continue
        fixed, offsets = layout
        ok = np.ones(m.shape[0], dtype=bool)
        for a, b in _ranges(fixed):
            ok &= (m[:, a:b] == m[0, a:b]).all(axis=1)
        rows, m = _keep(idx, m, ok, slow)
        stamp[rows] = _stamps(m)
        for a, (at, count) in zip(arrays, offsets, strict=True):
            if count:
                a[rows, : min(count, k)] = _column(m, at, "<f8", count)[:, :k]
        if flen > 1:
            uniq, inv = np.unique(m[:, 16 : 16 + flen - 1], axis=0, return_inverse=True)
            text = np.array([bytes(u).decode(errors="replace") for u in uniq], dtype=object)
            frames[rows] = text[np.ravel(inv)]
        good[rows] = True
    skipped = 0
    for i in slow:
        msg = decode("sensor_msgs/msg/JointState", msgs[i][1])
        if tuple(msg.name) != names:
            skipped += 1
            continue
        st = msg.header.stamp
        stamp[i] = st.sec * 1_000_000_000 + st.nanosec
        for a, key in zip(arrays, ("position", "velocity", "effort"), strict=True):
            v = np.asarray(getattr(msg, key), dtype=float)[:k]
            a[i, : v.size] = v
        frames[i] = msg.header.frame_id
        good[i] = True
    logs = np.fromiter((t for t, _ in msgs), dtype=np.int64, count=n)
    return Joints(
        stamp[good],
        logs[good],
        arrays[0][good],
        arrays[1][good],
        arrays[2][good],
        frames[good].tolist(),
        skipped,
    )


def read_joints_by_name(
    msgs: list[tuple[int, bytes]], names: tuple[str, ...]
) -> tuple[Joints, list[str]]:
    """:func:`read_joints` with the columns ``names``, and the names the messages lack: a bag
    of an earlier layout (other joint names, e.g. before positions were added) is read by name,
    the columns it does not have NaN.

    A bag whose every message has the first one's (other) names is read once, by those names:
    no message can have ``names`` then, so looking for them (each message decoded in full, as
    a message of another layout) would find none."""
    if not msgs:
        return read_joints(msgs, names), []
    try:
        recorded = tuple(decode("sensor_msgs/msg/JointState", msgs[0][1]).name)
    except Exception:  # noqa: BLE001 - a damaged first message: nothing more to read
        return read_joints(msgs, names), []
    shared = set(recorded) & set(names)
    old = None
    if recorded != names and shared:
        old = read_joints(msgs, recorded)
        if not old.skipped and old.stamp_ns.size == len(msgs):
            return _by_name(old, recorded, names)
    # a mixed bag (or the current layout): look for ``names`` first, as for any other
    cur = read_joints(msgs, names)
    if cur.stamp_ns.size or not shared:
        return cur, []
    old = read_joints(msgs, recorded) if old is None else old
    return _by_name(old, recorded, names) if old.stamp_ns.size else (cur, [])


def _by_name(
    old: Joints, recorded: tuple[str, ...], names: tuple[str, ...]
) -> tuple[Joints, list[str]]:
    """``old`` (read with the joint names ``recorded``) with the columns ``names``, NaN where
    it has none, and the names it lacks."""
    cols = [recorded.index(n) if n in recorded else -1 for n in names]

    def remap(a: np.ndarray) -> np.ndarray:
        out = np.full((a.shape[0], len(names)), np.nan)
        for i, j in enumerate(cols):
            if j >= 0:
                out[:, i] = a[:, j]
        return out

    missing = [n for n, j in zip(names, cols, strict=True) if j < 0]
    return replace(
        old, position=remap(old.position), velocity=remap(old.velocity), effort=remap(old.effort)
    ), missing


def _keep(idx: np.ndarray, m: np.ndarray, ok: np.ndarray, slow: list[int]):
    """The rows ``ok`` of a group (copied only when some are not); the others go to ``slow``."""
    if ok.all():
        return idx, m
    slow += idx[~ok].tolist()
    return idx[ok], m[ok]


def _ranges(positions: np.ndarray) -> list[tuple[int, int]]:
    """Sorted byte positions as contiguous ``[a, b)`` ranges."""
    p = np.unique(positions)
    if p.size == 0:
        return []
    cut = np.flatnonzero(np.diff(p) != 1) + 1
    return [(int(r[0]), int(r[-1]) + 1) for r in np.split(p, cut)]


def _stamps(m: np.ndarray) -> np.ndarray:
    """Header stamps [ns] of CDR messages given as rows of bytes."""
    sec = _column(m, 4, "<i4")[:, 0].astype(np.int64)
    return sec * 1_000_000_000 + _column(m, 8, "<u4")[:, 0]


def read_vectors(msgs: list[tuple[int, bytes]], msgtype: str) -> tuple[np.ndarray, np.ndarray]:
    """``(stamp_ns (n,), xyz (n, 3))`` of a ``geometry_msgs/Vector3Stamped`` topic (read with
    numpy by size and ``frame_id`` length like :func:`read_joints`; others decoded in full)."""
    n = len(msgs)
    stamp = np.zeros(n, dtype=np.int64)
    xyz = np.full((n, 3), np.nan)
    slow: list[int] = []
    for idx, m, flen in _groups(msgs):
        at = 4 + ((12 + flen + 7) & ~7)
        if m is None or flen < 1 or m.shape[1] != at + 24:
            slow += idx.tolist()
            continue
        ok = (m[:, 0] == 0) & (m[:, 1] == 1) & (m[:, 15 + flen] == 0)
        rows, m = _keep(idx, m, ok, slow)
        stamp[rows] = _stamps(m)
        xyz[rows] = _column(m, at, "<f8", 3)
    for i in slow:
        msg = decode(msgtype, msgs[i][1])
        s = msg.header.stamp
        stamp[i] = s.sec * 1_000_000_000 + s.nanosec
        xyz[i] = (msg.vector.x, msg.vector.y, msg.vector.z)
    return stamp, xyz
