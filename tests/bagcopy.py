"""Edited copies of a recorded bag for the tests that need a damaged or thinned one.

:func:`copy_bag` reads the source's serialized messages with the analysis' own MCAP scan
(:func:`kite_gu.analysis.rawbag.read_raw`, about 0.2 s for the reference bag's 78 851 messages
where iterating ``rosbags.highlevel.AnyReader`` takes 1.6 s) and writes them, edited, with
rosbags' rosbag2 writer (MCAP, uncompressed, ``metadata.yaml``) in the order they were logged.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path

import yaml

from kite_gu import bag as kbag
from kite_gu.analysis import rawbag

Edit = Callable[[str, int, bytes], Iterable[bytes]]
"""``edit(topic, k, raw)``: the raw messages to write in place of message ``k`` of ``topic``
(its index on that topic, from 0)"""


def _topics(src: Path) -> list[str]:
    meta = yaml.safe_load((src / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return [t["topic_metadata"]["name"] for t in meta["topics_with_message_count"]]


def copy_bag(src: Path, dst: Path, edit: Edit | None = None, drop: Iterable[str] = ()) -> Path:
    """A copy of the rosbag2 directory ``src`` at ``dst`` whose messages are ``edit``'s
    (default: all, unchanged) and without the topics ``drop`` (their connections too); a topic
    ``edit`` leaves without messages keeps its connection."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    dropped = set(drop)
    keep = [t for t in _topics(src) if t not in dropped]
    kept = set(keep)
    raw = rawbag.read_raw(src, lambda have: kept & have, keep, allow_truncated=False)
    store = kbag.jazzy_typestore()
    writer = Writer(dst, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    try:
        order = []
        for topic in keep:
            conn = writer.add_connection(topic, raw.topics[topic], typestore=store)
            for k, (t, data) in enumerate(raw.messages.get(topic, [])):
                out = [data] if edit is None else edit(topic, k, bytes(data))
                order.extend((t, len(order), conn, d) for d in out)
        order.sort(key=lambda m: (m[0], m[1]))  # by log time, each topic in its own order
        for t, _, conn, data in order:
            writer.write(conn, t, data)
    finally:
        writer.close()
    return dst
