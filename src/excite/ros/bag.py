"""``sensor_msgs/JointState`` messages read from a bag: ROS 2 (a folder with its
``metadata.yaml``, sqlite3 or mcap storage, or the storage file itself) or ROS 1 (a
``.bag`` file), with ``rosbags.highlevel.AnyReader`` (the extra ``excite[ros]``).

The messages become arrays in the robot's joint order, matched **by name** (any order,
other joints ignored): time from the header stamps (the bag's receive time when every
stamp is zero, announced), sorted and shifted to start at 0; messages of one stamp merged
(several publishers on one topic); repeated states dropped with a count; continuous
joints unwrapped (drivers wrap them at ±π); locked joints that move, or rest away from
their locked values, announced. Every problem is a :class:`~excite.errors.DataError`
naming the bag, the topic and the message (its 0-based index in the topic, and its
stamp), never an exception of ``rosbags``.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._report import progress_bar
from ..errors import DataError, ExciteWarning, OptionError

__all__ = ["BagInfo", "JointStates", "TopicSummary", "bag_info", "read_joint_states"]

JOINT_STATE = "sensor_msgs/msg/JointState"
#: A locked joint whose angle in the bag spans more than this, or rests farther than this
#: from its locked value (rad or m), is announced.
LOCKED_MOTION = 1e-3


@dataclass(frozen=True)
class TopicSummary:
    """One topic of a bag: its name, message type and message count."""

    name: str
    msgtype: str
    count: int


@dataclass(frozen=True)
class BagInfo:
    """What a bag holds (``excite bag-info``).

    Attributes
    ----------
    path
        The bag.
    topics
        Every topic, sorted by name.
    start, end
        The first and last receive times (integer nanoseconds, the bag's clock).
    joint_names
        For each ``sensor_msgs/JointState`` topic, the joint names its messages carry
        (in the order they first appear).
    """

    path: Path
    topics: tuple[TopicSummary, ...]
    start: int
    end: int
    joint_names: Mapping[str, tuple[str, ...]]

    @property
    def duration(self) -> float:
        """Seconds between the first and the last message."""
        return 1e-9 * (self.end - self.start)

    def table(self) -> str:
        """The topics with their types and counts, the time span and the joints."""
        lines = [f"{self.path}: {len(self.topics)} topics, {self.duration:.3f} s "
                 f"(receive times {_seconds(self.start)} to {_seconds(self.end)})"]  # fmt: skip
        width = max([len(t.name) for t in self.topics] + [5])
        for topic in self.topics:
            lines.append(f"  {topic.name:<{width}}  {topic.count:>8}  {topic.msgtype}")
        for name, joints in self.joint_names.items():
            lines.append(f"{name} joints: {', '.join(joints) if joints else '(none)'}")
        return "\n".join(lines)


@dataclass(frozen=True, eq=False)
class JointStates:
    """The JointState messages of one topic as (N, n) arrays in the robot's joint order.

    Attributes
    ----------
    path, topic
        Where they were read.
    joint_names
        The columns' joints (the robot's, in its order).
    t
        (N,) s from the first sample, strictly increasing.
    position
        (N, n) positions, continuous joints unwrapped.
    velocity, effort
        (N, n), or None when the messages carry none (empty arrays).
    clock
        ``"header"`` (the stamps) or ``"receive"`` (the bag's receive times, every stamp
        being zero).
    dropped
        Samples dropped for repeating the previous one's values at a new time.
    """

    path: Path
    topic: str
    joint_names: tuple[str, ...]
    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray | None
    effort: np.ndarray | None
    clock: str
    dropped: int


def _rosbags() -> Any:
    """``rosbags.highlevel`` (the extra ``excite[ros]``), with a message naming it."""
    try:
        import rosbags.highlevel
        import rosbags.typesys
    except ImportError:
        raise OptionError(
            'reading ROS bags needs the rosbags library: pip install "excite[ros]" '
            "(or pip install rosbags)",
            argument="path",
        ) from None
    return rosbags


@dataclass(frozen=True)
class _Message:
    """One JointState message: its index in the topic, stamp and receive time (integer
    nanoseconds: a float of seconds since 1970 resolves 0.2 µs only), and its joints'
    values, velocity or effort None when empty."""

    index: int
    stamp: int
    received: int
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray | None
    effort: np.ndarray | None

    def where(self, path: Path, topic: str) -> str:
        return f"{path}: {topic} message {self.index} (stamp {_seconds(self.stamp)} s)"


def _seconds(nanoseconds: int) -> str:
    """Integer nanoseconds as seconds with nine decimals, exactly."""
    sec, nanosec = divmod(int(nanoseconds), 10**9)
    return f"{sec}.{nanosec:09d}"


def _open(path: str | os.PathLike[str]) -> tuple[Path, Any]:
    """The bag's AnyReader, opened; a DataError for anything that is not a bag."""
    rosbags = _rosbags()
    path = Path(path)
    if not path.exists():
        raise DataError(f"{path}: no such bag (a ROS 2 bag folder, .db3, .mcap or ROS 1 .bag)")
    store = rosbags.typesys.get_typestore(rosbags.typesys.Stores.ROS2_HUMBLE)
    reader = rosbags.highlevel.AnyReader([path], default_typestore=store)
    try:
        reader.open()
    except Exception as exc:  # rosbags' own errors, and whatever a damaged file raises
        raise DataError(f"{path}: not a readable ROS bag ({type(exc).__name__}: {exc})") from None
    return path, reader


def _topics(reader: Any) -> tuple[TopicSummary, ...]:
    return tuple(TopicSummary(name, info.msgtype or "?", int(info.msgcount or 0))
                 for name, info in sorted(reader.topics.items()))  # fmt: skip


def _messages(path: Path, reader: Any, topic: str, *, progress: bool = False) -> Iterator[_Message]:
    """The topic's messages in the bag's order, checked one by one."""
    topics = _topics(reader)
    known = {t.name: t for t in topics}
    if topic not in known:
        listed = "; ".join(f"{t.name} ({t.msgtype}, {t.count})" for t in topics) or "none"
        raise DataError(f"{path}: no topic {topic}; the bag's topics: {listed}", column=topic)
    if known[topic].msgtype != JOINT_STATE:
        raise DataError(f"{path}: topic {topic} holds {known[topic].msgtype}, not "
                        f"{JOINT_STATE}", column=topic)  # fmt: skip
    connections = [c for c in reader.connections if c.topic == topic]
    bar = progress_bar(known[topic].count, f"reading {topic}", "msg") if progress else None
    try:
        for index, (connection, received, raw) in enumerate(reader.messages(connections)):
            try:
                message = reader.deserialize(raw, connection.msgtype)
                stamp = message.header.stamp
                nanoseconds = int(stamp.sec) * 10**9 + int(stamp.nanosec)
                names = tuple(str(name) for name in message.name)
                arrays = [np.asarray(getattr(message, k), dtype=float).ravel()
                          for k in ("position", "velocity", "effort")]  # fmt: skip
            except Exception as exc:  # a damaged message: rosbags' or numpy's words
                raise DataError(f"{path}: {topic} message {index} cannot be read "
                                f"({type(exc).__name__}: {exc})", row=index) from None  # fmt: skip
            item = _Message(index, nanoseconds, int(received), names, arrays[0],
                            arrays[1] if arrays[1].size else None,
                            arrays[2] if arrays[2].size else None)  # fmt: skip
            _check(item, path, topic)
            if bar is not None:
                bar.update()
            yield item
    except DataError:
        raise
    except Exception as exc:  # the storage itself fails part way (a truncated file)
        raise DataError(f"{path}: {topic}: the bag cannot be read to its end "
                        f"({type(exc).__name__}: {exc})") from None  # fmt: skip
    finally:
        if bar is not None:
            bar.close()


def _check(message: _Message, path: Path, topic: str) -> None:
    """Lists as long as the names (velocity, effort: or empty), names once each, finite."""
    n = len(message.names)
    for key in ("position", "velocity", "effort"):
        value = getattr(message, key)
        if value is not None and value.size != n:
            raise DataError(f"{message.where(path, topic)}: {n} names but {value.size} values of "
                            f"{key}", row=message.index, column=key)  # fmt: skip
        if value is not None and not np.isfinite(value).all():
            joint = message.names[int(np.flatnonzero(~np.isfinite(value))[0])]
            raise DataError(f"{message.where(path, topic)}: {key} of {joint} is not finite",
                            row=message.index, column=joint)  # fmt: skip
    if len(set(message.names)) != n:
        twice = sorted({name for name in message.names if message.names.count(name) > 1})
        raise DataError(f"{message.where(path, topic)}: joint {twice[0]} is named twice",
                        row=message.index, column=twice[0])  # fmt: skip


def bag_info(path: str | os.PathLike[str], *, progress: bool = False) -> BagInfo:
    """The topics of a bag, their types and message counts, the time span, and the joint
    names of its JointState topics (``excite bag-info``)."""
    path, reader = _open(path)
    try:
        topics = _topics(reader)
        joints: dict[str, tuple[str, ...]] = {}
        for topic in topics:
            if topic.msgtype == JOINT_STATE:
                seen: dict[str, None] = {}
                for message in _messages(path, reader, topic.name, progress=progress):
                    seen.update(dict.fromkeys(message.names))
                joints[topic.name] = tuple(seen)
        return BagInfo(path, topics, int(reader.start_time), int(reader.end_time), joints)
    finally:
        reader.close()


def read_joint_states(
    path: str | os.PathLike[str],
    joint_names: Sequence[str],
    *,
    topic: str = "/joint_states",
    continuous: Sequence[str] = (),
    locked: Mapping[str, float] | None = None,
    progress: bool = False,
) -> JointStates:
    """The JointState messages of ``topic`` as arrays of the joints ``joint_names``.

    Parameters
    ----------
    path
        A ROS 2 bag (its folder, or its .db3 / .mcap file) or a ROS 1 .bag file.
    joint_names
        The columns, by name (the robot's DOF order); other joints in the messages are
        ignored, and one that no message carries is a DataError naming it.
    topic
        The JointState topic.
    continuous
        Joints whose angle the driver wraps at ±π: unwrapped (``numpy.unwrap``).
    locked
        Joints the robot model locks, with their values: when the messages carry one, its
        motion (or its rest away from the locked value) is announced with an
        :class:`~excite.errors.ExciteWarning`.
    progress
        A progress bar on stderr while reading.

    Raises
    ------
    DataError
        Not a bag, no such topic (the message lists the bag's topics and types), a topic
        of another type, a message whose name and value lists differ in length, a value
        that is not finite, a joint that no message carries, two messages of one stamp
        with different values, messages that carry the joints apart at different stamps,
        velocities or efforts in some messages only.
    """
    names = tuple(joint_names)
    path, reader = _open(path)
    try:
        messages = [m for m in _messages(path, reader, topic, progress=progress)
                    if set(m.names) & set(names)]  # fmt: skip
    finally:
        reader.close()
    if not messages:
        raise DataError(f"{path}: {topic} carries none of the joints {', '.join(names)}",
                        column=topic)  # fmt: skip
    carried = set().union(*(m.names for m in messages))
    missing = [name for name in names if name not in carried]
    if missing:
        raise DataError(f"{path}: {topic}: no message carries joint {missing[0]} (the messages "
                        f"name {', '.join(sorted(carried))})", column=missing[0])  # fmt: skip
    clock = "header"
    if all(m.stamp == 0 for m in messages):
        clock = "receive"
        warnings.warn(f"{path}: {topic}: every header stamp is zero; the bag's receive times "
                      "stand in for them", ExciteWarning, stacklevel=3)  # fmt: skip
    elif any(m.stamp == 0 for m in messages):
        zero = next(m for m in messages if m.stamp == 0)
        raise DataError(f"{zero.where(path, topic)}: a zero header stamp among stamped "
                        "messages", row=zero.index, column="stamp")  # fmt: skip
    samples = _merge(messages, names, clock, path, topic)
    kept, dropped = _drop_repeated(samples)
    if dropped:
        warnings.warn(f"{path}: {topic}: dropped {dropped} of {len(samples)} samples that repeat "
                      "the previous sample's values (stale values at a new time)",
                      ExciteWarning, stacklevel=3)  # fmt: skip
    stamps = np.array([s[0] for s in kept], dtype=np.int64)
    position = np.array([[s[1][name][0] for name in names] for s in kept])
    for k, name in enumerate(names):
        if name in continuous:
            position[:, k] = np.unwrap(position[:, k])
    velocity, effort = (_column(kept, names, slot, path, topic) for slot in (1, 2))
    _announce_locked(messages, locked or {}, path, topic)
    return JointStates(path, topic, names, 1e-9 * (stamps - stamps[0]), position, velocity, effort,
                       clock, dropped)  # fmt: skip


#: A sample: (time in integer ns, {joint: (position, velocity or None, effort or None)},
#: its first message).
_Sample = tuple[int, dict[str, tuple[float, float | None, float | None]], "_Message"]


def _merge(
    messages: list[_Message], names: tuple[str, ...], clock: str, path: Path, topic: str
) -> list[_Sample]:
    """One sample per time: messages of one stamp merged (a joint given twice must agree),
    sorted by time; every sample must then hold every joint."""
    by_time: dict[int, _Sample] = {}
    for message in messages:
        time = message.stamp if clock == "header" else message.received
        sample = by_time.setdefault(time, (time, {}, message))
        for k, name in enumerate(message.names):
            if name not in names:
                continue
            value = (float(message.position[k]),
                     None if message.velocity is None else float(message.velocity[k]),
                     None if message.effort is None else float(message.effort[k]))  # fmt: skip
            if name in sample[1] and sample[1][name] != value:
                raise DataError(f"{message.where(path, topic)}: {name} differs from message "
                                f"{sample[2].index} of the same stamp ({sample[1][name]} then "
                                f"{value})", row=message.index, column=name)  # fmt: skip
            sample[1][name] = value
    samples = sorted(by_time.values(), key=lambda s: s[0])
    for _, values, first in samples:
        absent = [name for name in names if name not in values]
        if absent:
            raise DataError(f"{first.where(path, topic)}: the joints come in separate messages "
                            f"at different stamps (none of this stamp carries {absent[0]}); "
                            "publish them in one message per sample, or lock the joints of "
                            "the other publisher", row=first.index, column=absent[0])  # fmt: skip
    return samples


def _drop_repeated(samples: list[_Sample]) -> tuple[list[_Sample], int]:
    """The samples without those that repeat the previous one's values exactly."""
    kept = samples[:1]
    for sample in samples[1:]:
        if sample[1] != kept[-1][1]:
            kept.append(sample)
    return kept, len(samples) - len(kept)


def _column(
    samples: list[_Sample], names: tuple[str, ...], slot: int, path: Path, topic: str
) -> np.ndarray | None:
    """Velocities (slot 1) or efforts (slot 2): None when no sample has them, a DataError
    when some do and some do not."""
    values = [[s[1][name][slot] for name in names] for s in samples]
    have = np.array([[v is not None for v in row] for row in values])
    if not have.any():
        return None
    if not have.all():
        k = int(np.flatnonzero(~have.all(axis=1))[0])
        key = "velocity" if slot == 1 else "effort"
        raise DataError(f"{samples[k][2].where(path, topic)}: no {key}, where other messages "
                        f"have one", row=samples[k][2].index, column=key)  # fmt: skip
    return np.array(values, dtype=float)


def _announce_locked(
    messages: list[_Message], locked: Mapping[str, float], path: Path, topic: str
) -> None:
    """A warning for each locked joint the bag shows moving, or resting elsewhere."""
    for name, value in locked.items():
        angles = np.array([m.position[m.names.index(name)] for m in messages if name in m.names])
        if angles.size == 0:
            continue
        low, high = float(angles.min()), float(angles.max())
        if high - low > LOCKED_MOTION:
            warnings.warn(f"{path}: {topic}: locked joint {name} moves in the bag, from "
                          f"{low:.4g} to {high:.4g} (the model holds it at {value:.4g})",
                          ExciteWarning, stacklevel=4)  # fmt: skip
        elif abs(0.5 * (low + high) - value) > LOCKED_MOTION:
            warnings.warn(f"{path}: {topic}: locked joint {name} rests at {low:.4g} in the bag, "
                          f"the model holds it at {value:.4g}: lock it there",
                          ExciteWarning, stacklevel=4)  # fmt: skip
