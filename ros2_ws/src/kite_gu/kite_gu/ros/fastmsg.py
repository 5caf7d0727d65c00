"""Wire-level fast paths for the node graph: serialized message templates and raw-bytes readers.

Building an rclpy message and converting it for ``publish()`` (or converting a received one to
Python) costs more than most of what a node computes per control period. So the nodes publish
CDR templates with the stamp and float64 fields patched in place (``publisher.publish(bytes)``)
and subscribe with ``raw=True``, reading the exact layouts our own nodes publish straight from
the bytes. Whatever a reader does not take (another layout, another encoding, anything
malformed) the node hands to ``rclpy.serialization.deserialize_message`` and
``interface.check_joint_state`` as before, so refusals are judged and worded by the standard
decoder. The templates are made by ``rclpy.serialization.serialize_message`` itself, so the
layout is the standard serializer's; tests compare decoded messages field by field.

CDR (XCDR1, plain, little endian) as written by rmw_fastrtps: a 4-byte encapsulation header,
then the fields with alignment relative to the end of that header; a string is a uint32 length
(with the NUL) and the bytes with the NUL; a sequence a uint32 count, then the elements
(float64 elements aligned to 8 only when there is at least one). Padding bytes are not zeroed
by the serializer, so the readers skip them rather than compare them; ``serialize_message``
also returns its size estimate, which for a JointState with an empty array runs past the
content into uninitialized bytes, so JointState templates are cut to their content.

What each of our topics looks like is :mod:`kite_gu.ros.codecs`; the start-up helper
``when_connected`` that used to live here is :func:`kite_gu.ros.connect.when_connected`.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

CDR_LE = b"\x00\x01"  # encapsulation header: plain CDR, little endian
_U32 = struct.Struct("<I")
_STAMP = struct.Struct("<iI")
_HEADER = struct.Struct("<iII")  # stamp and the length of frame_id
SENT_SEC, SENT_NSEC = 0x5EC0_5EC0, 987_654_321  # sentinel stamp of the templates
_FIELDS = ("position", "velocity", "effort")


def clock_ns(data: bytes) -> int:
    """Sim time [ns] of a serialized ``rosgraph_msgs/Clock`` (CDR: 4-byte header, then
    ``int32 sec``, ``uint32 nanosec``; either byte order)."""
    sec, nsec = struct.unpack_from("<iI" if data[1] == 1 else ">iI", data, 4)
    return sec * 1_000_000_000 + nsec


def split_stamp(t: float) -> tuple[int, int]:
    """``(sec, nanosec)`` of ``t`` seconds, exactly as :func:`interface.to_time` rounds."""
    return divmod(int(round(t * 1e9)), 1_000_000_000)


def read_stamp(data: bytes) -> tuple[int, int] | None:
    """``(sec, nanosec)`` of the header of a little-endian CDR message, ``None`` if unreadable."""
    if data[:2] != CDR_LE or len(data) < 12:
        return None
    return _STAMP.unpack_from(data, 4)


def header_stamp_ns(data: bytes) -> int:
    """Stamp [ns] of a serialized message that starts with a ``std_msgs/Header`` (CDR: a
    4-byte encapsulation header, then ``int32 sec``, ``uint32 nanosec``; either byte order)."""
    order = "<" if data[1] & 1 else ">"
    sec, nsec = struct.unpack_from(order + "iI", data, 4)
    return sec * 1_000_000_000 + nsec


def read_frame_id(data: bytes) -> str | None:
    """``header.frame_id`` of a little-endian CDR message, ``None`` if unreadable."""
    if data[:2] != CDR_LE or len(data) < 16:
        return None
    (n,) = _U32.unpack_from(data, 12)
    if n < 1 or 16 + n > len(data):
        return None
    try:
        return data[16 : 16 + n - 1].decode()
    except UnicodeDecodeError:
        return None


def source_id(node_name: str) -> str:
    """The ``header.frame_id`` a commanding node puts on its commands: ``<node>:<pid>``, so
    the ground unit can tell two publishers of one command topic apart."""
    import os

    return f"{node_name}:{os.getpid()}"


def sentinels(start: int, n: int) -> list[float]:
    """Distinct float64 markers for the fields a template patches."""
    return [1e300 * (1.0 + (start + i) / 1024.0) for i in range(n)]


def _find(data: bytes, pattern: bytes, what: str) -> int:
    if data.count(pattern) != 1:
        raise RuntimeError(f"cannot locate {what} in the serialized template")
    return data.index(pattern)


class Wire:
    """Serialized message of a fixed layout; the stamp and runs of float64 fields are patched.

    Parameters
    ----------
    msg
        the message with ``header.stamp`` (or ``clock``) set to the sentinel stamp and each
        patched run of ``n`` float64 set to ``sentinels(start, n)``.
    runs : sequence of (int, int)
        ``(start, n)`` of each run, in the order :meth:`encode` takes them.
    """

    __slots__ = ("buf", "stamp_at", "runs")

    def __init__(self, msg, runs: Sequence[tuple[int, int]] = ()):
        data = serialize_message(msg)
        if data[:2] != CDR_LE:
            raise RuntimeError("serialized messages are not little-endian CDR")
        if isinstance(msg, JointState):
            # serialize_message returns the serializer's size estimate, which counts alignment
            # for empty float64 arrays: the bytes after the content are uninitialized memory
            # (they may even hold a copy of a sentinel). Keep the content only.
            size = joint_state_size(msg)
            if size > len(data):
                raise RuntimeError("serialized JointState shorter than its layout")
            data = data[:size]
        self.buf = bytearray(data)
        self.stamp_at = _find(data, _STAMP.pack(SENT_SEC, SENT_NSEC), "the stamp")
        self.runs = []
        for start, n in runs:
            packer = struct.Struct(f"<{n}d")
            at = _find(data, packer.pack(*sentinels(start, n)), f"float64 run {start}+{n}")
            self.runs.append((packer, at))

    def encode(self, sec: int, nsec: int, *values: Sequence[float]) -> bytes:
        buf = self.buf
        _STAMP.pack_into(buf, self.stamp_at, sec, nsec)
        for (packer, at), v in zip(self.runs, values, strict=True):
            packer.pack_into(buf, at, *v)
        return bytes(buf)


def joint_state_size(msg: JointState) -> int:
    """Length [bytes] of the CDR serialization of ``msg`` (with the encapsulation header)."""
    p = 12 + len(msg.header.frame_id.encode()) + 1  # stamp, frame_id (relative to the body)
    p = (p + 3) & ~3
    p += 4
    for name in msg.name:
        p = (p + 3) & ~3
        p += 4 + len(name.encode()) + 1
    for key in _FIELDS:
        n = len(getattr(msg, key))
        p = ((p + 3) & ~3) + 4
        if n:
            p = ((p + 7) & ~7) + 8 * n
    return 4 + p


def joint_template(names: tuple[str, ...], arrays: int, frame_id: str = "") -> JointState:
    """JointState template with the first ``arrays`` of position, velocity, effort all patched
    (runs ``(0, n)``, ``(n, n)``, ``(2 n, n)`` with ``n = len(names)``)."""
    msg = JointState()
    msg.header.stamp = Time(sec=SENT_SEC, nanosec=SENT_NSEC)
    msg.header.frame_id = frame_id
    msg.name = list(names)
    n = len(names)
    for i, key in enumerate(_FIELDS[:arrays]):
        setattr(msg, key, sentinels(i * n, n))
    return msg


def joint_wire(
    names: tuple[str, ...],
    frame_id: str = "",
    position: int = 0,
    velocity: int = 0,
    effort: int = 0,
) -> Wire:
    """:class:`Wire` of a JointState with ``names`` and ``frame_id``.

    For each array given a count ``k > 0`` the array has ``len(names)`` values: the first ``k``
    are patched, the others are NaN. Arrays with ``k = 0`` are empty. :meth:`Wire.encode` takes
    one run of ``k`` values for each such array, in the order position, velocity, effort.
    """
    msg = JointState()
    msg.header.stamp = Time(sec=SENT_SEC, nanosec=SENT_NSEC)
    msg.header.frame_id = frame_id
    msg.name = list(names)
    n = len(names)
    runs, start = [], 0
    for key, k in zip(_FIELDS, (position, velocity, effort), strict=True):
        if k:
            if k > n:
                raise ValueError(f"{key}: {k} patched values for {n} names")
            setattr(msg, key, sentinels(start, k) + [float("nan")] * (n - k))
            runs.append((start, k))
            start += k
    return Wire(msg, runs)


class WireCache:
    """:class:`Wire` per ``frame_id`` (which moves the fields behind it), built on first use.

    ``get`` returns ``None`` when a template cannot be built for a ``frame_id`` (the caller then
    publishes a message built the standard way). At most ``size`` templates are kept.
    """

    __slots__ = ("_make", "_wires", "_size")

    def __init__(self, make: Callable[[str], Wire], size: int = 64):
        self._make = make
        self._wires: dict[str, Wire] = {}
        self._size = size

    def get(self, frame_id: str) -> Wire | None:
        w = self._wires.get(frame_id)
        if w is None:
            try:
                w = self._make(frame_id)
            except (RuntimeError, ValueError, TypeError, AssertionError):
                return None
            if len(self._wires) < self._size:
                self._wires[frame_id] = w
        return w


def vector_template(frame_id: str) -> Vector3Stamped:
    msg = Vector3Stamped()
    msg.header.stamp = Time(sec=SENT_SEC, nanosec=SENT_NSEC)
    msg.header.frame_id = frame_id
    msg.vector.x, msg.vector.y, msg.vector.z = sentinels(0, 3)
    return msg


def odom_template() -> Odometry:
    msg = Odometry()
    msg.header.stamp = Time(sec=SENT_SEC, nanosec=SENT_NSEC)
    msg.header.frame_id = "gu"
    msg.child_frame_id = "kite"
    p, v = msg.pose.pose.position, msg.twist.twist.linear
    p.x, p.y, p.z = sentinels(0, 3)
    v.x, v.y, v.z = sentinels(3, 3)
    return msg


def parse_joint_state(data: bytes) -> tuple[int, tuple[str, ...], tuple[tuple[float, ...], ...]]:
    """Stamp [ns], names and (position, velocity, effort) of a little-endian CDR JointState.

    Raises ``ValueError`` (or ``struct.error``, ``UnicodeDecodeError``) on anything else; the
    caller then falls back to ``deserialize_message``.
    """
    if data[:2] != CDR_LE:
        raise ValueError("not little-endian CDR")
    b = 4  # CDR alignment is relative to the end of the encapsulation header
    sec, nsec = _STAMP.unpack_from(data, b)
    p = 8
    (n,) = _U32.unpack_from(data, b + p)
    p += 4 + n  # frame_id
    p = (p + 3) & ~3
    (count,) = _U32.unpack_from(data, b + p)
    p += 4
    if count > 64:
        raise ValueError("too many names")
    names = []
    for _ in range(count):
        p = (p + 3) & ~3
        (n,) = _U32.unpack_from(data, b + p)
        p += 4
        if n < 1 or b + p + n > len(data):
            raise ValueError("bad string")
        names.append(data[b + p : b + p + n - 1].decode())
        p += n
    arrays = []
    for _ in range(3):
        p = (p + 3) & ~3
        (count,) = _U32.unpack_from(data, b + p)
        p += 4
        if count:
            if count > 64:
                raise ValueError("array too long")
            p = (p + 7) & ~7
            arrays.append(struct.unpack_from(f"<{count}d", data, b + p))
            p += 8 * count
        else:
            arrays.append(())
    return sec * 1_000_000_000 + nsec, tuple(names), tuple(arrays)


class JointReader:
    """Reads JointState bytes of one exact layout: the joint ``names`` and, for position,
    velocity and effort, ``counts`` values each (0 or ``len(names)``), with any ``frame_id``.

    :meth:`read` returns ``(sec, nanosec, frame_id, position, velocity, effort)`` with the
    arrays as tuples, or ``None`` for anything else: another layout or encoding, a truncated
    buffer, a ``frame_id`` that is not plain UTF-8 text. The caller then decodes the message in
    full and validates it as before. One ``struct`` call reads the names, counts and values
    (skipping the padding, whatever its content); one tuple comparison checks names and counts.
    """

    __slots__ = ("names", "counts", "_layouts")

    def __init__(self, names: tuple[str, ...], counts: tuple[int, int, int]):
        n = len(names)
        if any(c not in (0, n) for c in counts) or len(counts) != 3:
            raise ValueError(f"counts must be 0 or {n} for position, velocity, effort")
        self.names = tuple(names)
        self.counts = tuple(counts)
        # The names start 4-aligned; what follows depends on that offset modulo 8 only.
        self._layouts = (self._compile(0), None, None, None, self._compile(4))

    def _compile(self, at: int):
        fmt, head = ["<"], []
        pos = at

        def pad(align: int) -> None:
            nonlocal pos
            k = (-pos) % align
            if k:
                fmt.append(f"{k}x")
                pos += k

        fmt.append("I")
        pos += 4
        head.append(len(self.names))
        for name in self.names:
            raw = name.encode() + b"\0"
            pad(4)
            fmt.append(f"I{len(raw)}s")
            pos += 4 + len(raw)
            head += [len(raw), raw]
        checks, spans, i = [], [], len(head)
        for count in self.counts:
            pad(4)
            fmt.append("I")
            pos += 4
            checks.append((i, count))
            i += 1
            if count:
                pad(8)
                fmt.append(f"{count}d")
                pos += 8 * count
            spans.append((i, i + count))
            i += count
        return struct.Struct("".join(fmt)), tuple(head), tuple(checks), tuple(spans)

    def read(self, data: bytes):
        if data[:2] != CDR_LE:
            return None
        try:
            sec, nsec, n = _HEADER.unpack_from(data, 4)
            if n < 1 or data[15 + n] != 0:
                return None
            at = (12 + n + 3) & ~3  # the names, relative to the CDR body
            st, head, checks, spans = self._layouts[at & 7]
            v = st.unpack_from(data, 4 + at)
        except (struct.error, IndexError):
            return None
        if v[: len(head)] != head:
            return None
        for i, count in checks:
            if v[i] != count:
                return None
        if n == 1:
            frame_id = ""
        else:
            raw = data[16 : 15 + n]
            if b"\0" in raw:
                return None
            try:
                frame_id = raw.decode()
            except UnicodeDecodeError:
                return None
        (a, b), (c, d), (e, f) = spans
        return sec, nsec, frame_id, v[a:b], v[c:d], v[e:f]


def __getattr__(name: str):
    # the old home of when_connected (a graph helper, not a wire format): still importable
    if name == "when_connected":
        from .connect import when_connected

        return when_connected
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
