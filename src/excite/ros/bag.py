"""``sensor_msgs/JointState`` messages read from a bag: ROS 2 (a folder with its
``metadata.yaml``, sqlite3 or mcap storage, or the storage file itself) or ROS 1 (a
``.bag`` file), with ``rosbags.highlevel.AnyReader`` (the extra ``excite[ros]``).

The messages become arrays in the robot's joint order, matched **by name** (any order,
other joints ignored): time from the header stamps (the bag's receive time when every
stamp is zero, announced), sorted and shifted to start at 0; messages of one stamp merged
(several publishers on one topic); repeated states dropped with a count; continuous
joints unwrapped (drivers wrap them at ±π); locked joints that move, or rest away from
their locked values, announced (from any message that carries them). Only the robot's
joints are checked: NaN in a joint it does not have is not its business, and a velocity
or effort that is NaN on every joint of a message is absent there (ros2_control's
joint_state_broadcaster publishes NaN for an interface a joint lacks). Every problem is
a :class:`~excite.errors.DataError` naming the bag, the topic and the message (its
0-based index in the topic, and its stamp), not an exception of ``rosbags``.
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
        count = f"{len(self.topics)} topic" + ("" if len(self.topics) == 1 else "s")
        lines = [f"{self.path}: {count}, {self.duration:.3f} s "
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
    nanoseconds: a float of seconds since 1970 resolves 0.2 µs only), its names and its
    position, velocity and effort lists (velocity or effort None when empty)."""

    index: int
    stamp: int
    received: int
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray | None
    effort: np.ndarray | None

    def where(self, path: Path, topic: str) -> str:
        when = f"stamp {_seconds(self.stamp)} s" if self.stamp else \
            f"stamp 0, received at {_seconds(self.received)} s"  # fmt: skip
        return f"{path}: {topic} message {self.index} ({when})"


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
    try:
        reader = rosbags.highlevel.AnyReader([path], default_typestore=store)
        reader.open()
    except Exception as exc:  # rosbags' own errors, and whatever a damaged file raises
        raise DataError(f"{path}: not a readable ROS bag: expected a ROS 2 bag folder (with "
                        "its metadata.yaml), its .db3 or .mcap file, or a ROS 1 .bag "
                        f"({type(exc).__name__}: {exc})") from None  # fmt: skip
    return path, reader


def _topics(reader: Any) -> tuple[TopicSummary, ...]:
    return tuple(TopicSummary(name, info.msgtype or "?", int(info.msgcount or 0))
                 for name, info in sorted(reader.topics.items()))  # fmt: skip


def _messages(path: Path, reader: Any, topic: str, *, progress: bool = False) -> Iterator[_Message]:
    """The topic's messages in the bag's order, as they are (checked by their reader)."""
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
                arrays = [np.asarray(getattr(message, k), dtype=float).ravel()
                          for k in ("position", "velocity", "effort")]  # fmt: skip
                item = _Message(index, nanoseconds, int(received), tuple(message.name),
                                arrays[0], arrays[1] if arrays[1].size else None,
                                arrays[2] if arrays[2].size else None)  # fmt: skip
            except Exception as exc:  # a damaged message: rosbags' or numpy's words
                raise DataError(f"{path}: {topic} message {index} cannot be read "
                                f"({type(exc).__name__}: {exc})", row=index) from None  # fmt: skip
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


def bag_info(path: str | os.PathLike[str], *, progress: bool = False) -> BagInfo:
    """The topics of a bag, their types and message counts, the time span (0 to 0 for a
    bag without messages), and the joint names of its JointState topics (``excite
    bag-info``)."""
    path, reader = _open(path)
    try:
        topics = _topics(reader)
        joints: dict[str, tuple[str, ...]] = {}
        for topic in topics:
            if topic.msgtype == JOINT_STATE:
                seen: dict[str, None] = {}
                for message in _messages(path, reader, topic.name, progress=progress):
                    seen.update(dict.fromkeys(message.names))
                joints[topic.name] = tuple(str(name) for name in seen)
        empty = not any(t.count for t in topics)
        start, end = (0, 0) if empty else (int(reader.start_time), int(reader.end_time))
        return BagInfo(path, topics, start, end, joints)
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
        Joints the robot model locks, with their values: when a message carries one (the
        robot's or another publisher's), its motion, or its rest away from the locked
        value, is announced with an :class:`~excite.errors.ExciteWarning`.
    progress
        A progress bar on stderr while reading.

    Messages whose header stamp is zero among stamped ones (a driver's first messages
    before its clock runs) are dropped with a warning that counts them; when every stamp
    is zero the receive times stand in (announced).

    Raises
    ------
    DataError
        Not a bag, no such topic (the message lists the bag's topics and types), a topic
        of another type or without messages, a message whose name and value lists differ
        in length, a value of a robot joint that is not finite, a joint that no message
        carries, two messages of one stamp with different values, messages that carry
        the joints apart at different stamps, velocities or efforts in some messages only.
    """
    names = tuple(joint_names)
    wanted, watched = set(names), set(locked or {})
    path, reader = _open(path)
    try:
        used, locked_messages, count = [], [], 0
        for message in _messages(path, reader, topic, progress=progress):
            count += 1
            carried = set(message.names)
            if carried & wanted:
                used.append(message)
            if carried & watched:
                locked_messages.append(message)
    finally:
        reader.close()
    if not used:
        raise DataError(f"{path}: {topic} carries none of the joints {', '.join(names)} "
                        f"({count} messages)", column=topic)  # fmt: skip
    carried = set().union(*(m.names for m in used))
    missing = [name for name in names if name not in carried]
    if missing:
        listed = ", ".join(sorted(map(str, carried)))
        raise DataError(f"{path}: {topic}: no message carries joint {missing[0]} (the messages "
                        f"name {listed})", column=missing[0])  # fmt: skip
    used, clock = _clock(used, path, topic)
    rows = _Rows.of(used, names, path, topic)
    samples = rows.merged(clock, path, topic)
    now, before = samples.values[1:], samples.values[:-1]
    same = (now == before) | (np.isnan(now) & np.isnan(before))  # an absent value repeats too
    kept = np.r_[True, ~same.all(axis=(1, 2))]
    dropped = int((~kept).sum())
    if dropped:
        warnings.warn(f"{path}: {topic}: dropped {dropped} of {len(kept)} samples that repeat "
                      "the previous sample's values (stale values at a new time)",
                      ExciteWarning, stacklevel=3)  # fmt: skip
    times, values = samples.times[kept], samples.values[kept]
    position = values[:, 0].copy()
    for k, name in enumerate(names):
        if name in continuous:
            position[:, k] = np.unwrap(position[:, k])
    velocity, effort = (rows.column(values, slot, path, topic) for slot in (1, 2))
    _announce_locked(locked_messages, locked or {}, path, topic)
    return JointStates(path, topic, names, 1e-9 * (times - times[0]), position, velocity,
                       effort, clock, dropped)  # fmt: skip


def _clock(messages: list[_Message], path: Path, topic: str) -> tuple[list[_Message], str]:
    """The messages with a time, and which clock gives it: the header stamps, or the
    receive times when every stamp is zero (announced); zero stamps among others are
    dropped (announced)."""
    zero = [m for m in messages if m.stamp == 0]
    if len(zero) == len(messages):
        warnings.warn(f"{path}: {topic}: every header stamp is zero; the bag's receive times "
                      "stand in for them", ExciteWarning, stacklevel=4)  # fmt: skip
        return messages, "receive"
    if zero:
        warnings.warn(f"{path}: {topic}: dropped {len(zero)} of {len(messages)} messages whose "
                      f"header stamp is zero (the first: message {zero[0].index})",
                      ExciteWarning, stacklevel=4)  # fmt: skip
    return [m for m in messages if m.stamp != 0], "header"


@dataclass(frozen=True)
class _Samples:
    """(S,) integer-nanosecond times, strictly increasing, and (S, 3, n) values: position,
    velocity, effort per joint (NaN where a message had no velocity or effort)."""

    times: np.ndarray
    values: np.ndarray


@dataclass(frozen=True)
class _Rows:
    """Every used message as one row: (M, 3, n) values of the joints (NaN where not
    carried or absent), (M, 3, n) masks of what it carries, its time and the message."""

    values: np.ndarray
    given: np.ndarray
    messages: list[_Message]
    names: tuple[str, ...]

    @classmethod
    def of(cls, messages: list[_Message], names: tuple[str, ...], path: Path, topic: str) -> _Rows:
        """The rows, checked: lists as long as the names (velocity, effort: or empty), each
        name once, the robot's joints' values finite (a velocity or effort NaN on all of
        them: absent). Vectorised over the messages of each name list; an error names the
        earliest message at fault."""
        keys = ("position", "velocity", "effort")
        for message in messages:  # lengths first: the arrays below need them
            for key in keys:
                value = getattr(message, key)
                if value is not None and value.size != len(message.names):
                    raise DataError(f"{message.where(path, topic)}: {len(message.names)} names "
                                    f"but {value.size} values of {key}", row=message.index,
                                    column=key)  # fmt: skip
        n = len(names)
        values = np.full((len(messages), 3, n), np.nan)
        given = np.zeros((len(messages), 3, n), dtype=bool)
        groups: dict[tuple[str, ...], list[int]] = {}
        for row, message in enumerate(messages):
            groups.setdefault(message.names, []).append(row)
        faults: list[tuple[int, int, str]] = []  # (message index, row, key) not finite
        for carried, rows in groups.items():
            _check_names(messages[rows[0]], path, topic)
            at = {name: k for k, name in enumerate(carried)}
            target = np.array([k for k, name in enumerate(names) if name in at], dtype=int)
            source = np.array([at[names[k]] for k in target], dtype=int)
            for slot, key in enumerate(keys):
                present = [r for r in rows if getattr(messages[r], key) is not None]
                if not present:
                    continue
                picked = np.stack([getattr(messages[r], key) for r in present])[:, source]
                keep = ~np.isnan(picked).all(axis=1) if slot else np.ones(len(present), bool)
                bad = keep & ~np.isfinite(picked).all(axis=1)
                faults += [
                    (messages[present[i]].index, present[i], key) for i in np.flatnonzero(bad)[:1]
                ]
                chosen = np.asarray(present)[keep]
                values[chosen[:, None], slot, target[None, :]] = picked[keep]
                given[chosen[:, None], slot, target[None, :]] = True
        if faults:
            _, row, key = min(faults)
            message = messages[row]
            value = getattr(message, key)
            joint = next(name for name in names if name in message.names
                         and not np.isfinite(value[message.names.index(name)]))  # fmt: skip
            raise DataError(f"{message.where(path, topic)}: {key} of {joint} is not finite",
                            row=message.index, column=joint)  # fmt: skip
        return cls(values, given, messages, names)

    def merged(self, clock: str, path: Path, topic: str) -> _Samples:
        """One sample per time, sorted: messages of one time merged (a value given twice
        must agree); every sample must then hold every joint's position."""
        times = np.array([m.stamp if clock == "header" else m.received for m in self.messages],
                         dtype=np.int64)  # fmt: skip
        order = np.argsort(times, kind="stable")
        times, values, given = times[order], self.values[order], self.given[order]
        first = np.r_[True, times[1:] != times[:-1]]
        starts = np.flatnonzero(first)
        merged, held = values[starts].copy(), given[starts].copy()
        for s in np.flatnonzero(np.diff(np.r_[starts, len(times)]) > 1):  # shared times
            lo = int(starts[s])
            hi = int(starts[s + 1]) if s + 1 < len(starts) else len(times)
            for row in range(lo + 1, hi):
                both = held[s] & given[row]
                if (merged[s][both] != values[row][both]).any():
                    slot, joint = np.argwhere(both & (merged[s] != values[row]))[0]
                    message, other = self.messages[order[row]], self.messages[order[lo]]
                    key = ("position", "velocity", "effort")[slot]
                    raise DataError(f"{message.where(path, topic)}: the {key} of "
                                    f"{self.names[int(joint)]} differs from message "
                                    f"{other.index} of the same time", row=message.index,
                                    column=self.names[int(joint)])  # fmt: skip
                merged[s][given[row]] = values[row][given[row]]
                held[s] |= given[row]
        absent = ~held[:, 0].all(axis=1)
        if absent.any():
            at = int(np.flatnonzero(absent)[0])
            message = self.messages[order[starts[at]]]
            joint = self.names[int(np.flatnonzero(~held[at, 0])[0])]
            raise DataError(f"{message.where(path, topic)}: the joints come in separate messages "
                            f"at different stamps (none of this stamp carries {joint}); publish "
                            "them in one message per sample, or lock the joints of the other "
                            "publisher", row=message.index, column=joint)  # fmt: skip
        return _Samples(times[starts], merged)

    def column(self, values: np.ndarray, slot: int, path: Path, topic: str) -> np.ndarray | None:
        """Velocities (slot 1) or efforts (slot 2) of the samples: None when none has
        them, a DataError when some do and some do not."""
        have = ~np.isnan(values[:, slot])
        if not have.any():
            return None
        if not have.all():
            key = ("velocity", "effort")[slot - 1]
            lacking = [m for m in self.messages if getattr(m, key) is None
                       or np.isnan(getattr(m, key)).all()]  # fmt: skip
            where = lacking[0].where(path, topic) if lacking else f"{path}: {topic}"
            raise DataError(f"{where}: no {key}, where other messages have one",
                            row=lacking[0].index if lacking else None, column=key)  # fmt: skip
        return values[:, slot].copy()


def _check_names(message: _Message, path: Path, topic: str) -> None:
    """Each joint named once."""
    if len(set(message.names)) != len(message.names):
        twice = sorted({n for n in message.names if message.names.count(n) > 1})
        raise DataError(f"{message.where(path, topic)}: joint {twice[0]} is named twice",
                        row=message.index, column=twice[0])  # fmt: skip


def _announce_locked(
    messages: list[_Message], locked: Mapping[str, float], path: Path, topic: str
) -> None:
    """A warning for each locked joint the bag shows moving, or resting elsewhere."""
    for name, value in locked.items():
        angles = np.array([m.position[m.names.index(name)] for m in messages
                           if name in m.names and m.position.size == len(m.names)])  # fmt: skip
        angles = angles[np.isfinite(angles)]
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
