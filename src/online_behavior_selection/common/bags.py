"""Reading ROS 1 bags without a ROS runtime (rosbags), with this package's message types known.

    with open_bag(path) as reader:
        for topic, time_ns, msg in messages(reader, ["/wam/pose"]):
            ...

The typestore is ROS 1 Noetic's plus every msg/*.msg of the package, so a bag with
/supervisor/belief or /ball_detector/balls deserialises like any other."""

from __future__ import annotations

import contextlib
import functools
import pathlib
from collections.abc import Iterable, Iterator

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

PACKAGE = "online_behavior_selection"
MSG_DIR = pathlib.Path(__file__).resolve().parents[3] / "msg"


class BagError(ValueError):
    """A bag cannot be read, or lacks what the reader needs; the message names the bag."""


@functools.cache
def package_typestore():
    """ROS 1 Noetic's message types and the package's own (one store per process: building it
    parses every .msg file)."""
    store = get_typestore(Stores.ROS1_NOETIC)
    types = {}
    for path in sorted(MSG_DIR.glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"{PACKAGE}/msg/{path.stem}"))
    store.register(types)
    return store


@contextlib.contextmanager
def open_bag(path) -> Iterator[AnyReader]:
    """An open reader of the bag at `path`; BagError naming it when it is missing or cannot be
    opened. (Damage found later, while messages are read, raises rosbags' own errors.)"""
    path = pathlib.Path(path)
    if not path.exists():
        raise BagError(f"{path}: bag not found")
    try:
        reader = AnyReader([path], default_typestore=package_typestore())
        reader.open()
    except Exception as e:  # rosbags raises its own types for every kind of damage
        raise BagError(f"{path}: cannot read bag ({type(e).__name__}: {e})") from None
    try:
        yield reader
    finally:
        reader.close()


def connections(reader, topics: Iterable[str], required: Iterable[str] = ()) -> list:
    """The reader's connections on `topics`; BagError naming the bag and what is missing when a
    topic of `required` has none."""
    topics = set(topics)
    found = [c for c in reader.connections if c.topic in topics]
    missing = sorted(set(required) - {c.topic for c in found})
    if missing:
        bag = ", ".join(str(p) for p in reader.paths)
        present = sorted({c.topic for c in reader.connections})
        raise BagError(f"{bag}: no topic {', '.join(missing)} (bag has {present})")
    return found


def messages(reader, topics: Iterable[str], required: Iterable[str] = ()) -> Iterator[tuple]:
    """(topic, bag time in ns, deserialised message) of `topics`, in bag-time order."""
    conns = connections(reader, topics, required)
    if not conns:
        return
    for conn, time_ns, raw in reader.messages(connections=conns):
        yield conn.topic, time_ns, reader.deserialize(raw, conn.msgtype)


def stamp_ns(msg) -> int:
    """A message's header stamp in integer nanoseconds (exact, for comparing stamps)."""
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


def stamp_seconds(msg) -> float:
    """A message's header stamp in seconds (rosbags' Time has sec and nanosec)."""
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
