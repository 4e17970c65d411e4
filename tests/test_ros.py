"""ROS in and out: JointState bags written with rosbags itself (ROS 2 sqlite3 and mcap,
ROS 1) from simulated logs with known answers, and JointTrajectory goals checked against
the quintic a controller's spline makes from their points."""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import scipy.interpolate

import excite
from excite.cli import main
from excite.identification.identification import RIGID_FIT
from excite.ros.bag import bag_info, read_joint_states

yaml = pytest.importorskip("yaml")
rosbags_typesys = pytest.importorskip("rosbags.typesys")
from rosbags.rosbag1 import Writer as Ros1Writer  # noqa: E402
from rosbags.rosbag2 import StoragePlugin  # noqa: E402
from rosbags.rosbag2 import Writer as Ros2Writer  # noqa: E402

STORAGES = ["sqlite3", "mcap", "ros1"]
#: The stamps of the written bags start here (integer ns): a robot's clock, not 0.
START = 1_700_000_000_250_000_000


def nanoseconds(t: np.ndarray) -> np.ndarray:
    """START + t as integer nanoseconds."""
    return START + np.round(np.asarray(t) * 1e9).astype(np.int64)


def write_bag(
    path: Path,
    t: np.ndarray,
    names: list[str],
    position: np.ndarray,
    velocity: np.ndarray | None,
    effort: np.ndarray | None,
    *,
    storage: str = "sqlite3",
    stamps: np.ndarray | None = None,
    topic: str = "/joint_states",
    extra: dict[str, object] | None = None,
) -> Path:
    """A bag of JointState messages, one per row (columns in the order of ``names``);
    ``stamps``: the header stamps in ns (default START + t; the receive time is
    always START + t); ``extra``: more topics, {topic: [std_msgs/String text, ...]}."""
    store = rosbags_typesys.get_typestore(
        rosbags_typesys.Stores.ROS1_NOETIC
        if storage == "ros1"
        else rosbags_typesys.Stores.ROS2_HUMBLE
    )
    types = store.types
    kind = "sensor_msgs/msg/JointState"
    stamps = nanoseconds(t) if stamps is None else stamps
    received = nanoseconds(t)
    empty = np.array([], dtype=float)

    def message(k: int):
        sec, nanosec = divmod(int(stamps[k]), 10**9)
        stamp = types["builtin_interfaces/msg/Time"](sec=int(sec), nanosec=int(nanosec))
        ros1 = {"seq": k} if storage == "ros1" else {}
        header = types["std_msgs/msg/Header"](stamp=stamp, frame_id="", **ros1)
        return types[kind](
            header=header, name=list(names), position=np.array(position[k], dtype=float),
            velocity=empty if velocity is None else np.array(velocity[k], dtype=float),
            effort=empty if effort is None else np.array(effort[k], dtype=float),
        )  # fmt: skip

    serialize = store.serialize_ros1 if storage == "ros1" else store.serialize_cdr
    if storage == "ros1":
        path = path.with_suffix(".bag")
        writer = Ros1Writer(path)
    else:
        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        writer = Ros2Writer(path, version=9, storage_plugin=plugin)
    with writer:
        connection = writer.add_connection(topic, kind, typestore=store)
        text = {name: writer.add_connection(name, "std_msgs/msg/String", typestore=store)
                for name in (extra or {})}  # fmt: skip
        for k in range(len(t)):
            writer.write(connection, int(received[k]), serialize(message(k), kind))
        for name, items in (extra or {}).items():
            for k, item in enumerate(items):  # type: ignore[attr-defined]
                raw = serialize(types["std_msgs/msg/String"](data=item), "std_msgs/msg/String")
                writer.write(text[name], START + k, raw)
    return path


@pytest.fixture(scope="module")
def paper_log(paper_robot, paper_trajectory):
    """A simulated log without the samples that repeat exactly (a noise-free log holds
    still at its end; a bag's reader drops those, see the test of repeats)."""
    log = excite.simulate(paper_robot, paper_trajectory, rate=200.0)
    return log.select(~log.repeated())


def shuffled_bag(tmp_path: Path, log, storage: str, **keywords) -> Path:
    """The log as a bag with its joints in another order and an extra joint."""
    order = [2, 0, 1]
    names = ["joint3", "joint1", "joint2", "gripper"]
    grip = np.full((log.samples, 1), 0.02)
    return write_bag(
        tmp_path / f"bag_{storage}", log.t, names,
        np.hstack([log.q[:, order], grip]), np.hstack([log.qd[:, order], 0 * grip]),
        np.hstack([log.tau[:, order], 0 * grip]), storage=storage, **keywords,
    )  # fmt: skip


@pytest.mark.parametrize("storage", STORAGES)
def test_the_bag_route_gives_the_csv_route_log_and_estimate(
    tmp_path, paper_robot, paper_base, paper_log, storage
):
    bag = shuffled_bag(tmp_path, paper_log, storage)
    read = excite.Measurements.from_bag(bag, robot=paper_robot)
    # the stamps hold nanoseconds: t to 1e-9 s, the values exactly
    np.testing.assert_allclose(read.t, paper_log.t, rtol=0, atol=1e-9)
    for key in ("q", "qd", "tau"):
        np.testing.assert_array_equal(getattr(read, key), getattr(paper_log, key))
    csv = excite.Measurements.from_csv(paper_log.to_csv(tmp_path / "log.csv"))
    by_csv = excite.identify(paper_robot, paper_base, csv, **RIGID_FIT)
    by_bag = excite.identify(paper_robot, paper_base, read, **RIGID_FIT)
    np.testing.assert_allclose(by_bag.estimate, by_csv.estimate, rtol=1e-9, atol=1e-12)
    truth = paper_base.values(paper_robot)
    assert np.linalg.norm(by_bag.estimate - truth) < 1e-4 * np.linalg.norm(truth)


def test_velocities_absent_are_estimated_and_currents_read(tmp_path, paper_robot, paper_log):
    names = list(paper_robot.joint_names)
    bag = write_bag(tmp_path / "b", paper_log.t, names, paper_log.q, None, paper_log.tau)
    read = excite.Measurements.from_bag(bag, robot=paper_robot, quantity="current")
    assert read.qd_estimated and read.tau is None
    np.testing.assert_array_equal(read.current, paper_log.tau)
    csv = excite.Measurements(paper_log.t, paper_log.q, None, paper_log.tau)
    np.testing.assert_allclose(read.qd, csv.qd, rtol=0, atol=1e-6 * np.abs(csv.qd).max())


def test_zero_stamps_take_the_receive_time(tmp_path, paper_robot, paper_log):
    names = list(paper_robot.joint_names)
    bag = write_bag(tmp_path / "b", paper_log.t, names, paper_log.q, paper_log.qd,
                    paper_log.tau, stamps=np.zeros(paper_log.samples, dtype=np.int64))  # fmt: skip
    with pytest.warns(excite.ExciteWarning, match="every header stamp is zero"):
        read = excite.Measurements.from_bag(bag, robot=paper_robot)
    np.testing.assert_allclose(read.t, paper_log.t, rtol=0, atol=1e-9)


def test_out_of_order_stamps_are_sorted_and_repeats_dropped(tmp_path, paper_robot, paper_log):
    """Messages received in order whose stamps are not (two swapped), and the last one's
    values written again at a later stamp."""
    names = list(paper_robot.joint_names)
    rows = np.r_[0:50, 51, 50, 52:60, 59]
    stamps = nanoseconds(paper_log.t[rows])
    stamps[-1] = nanoseconds(paper_log.t[60])  # stale values at a new time
    bag = write_bag(tmp_path / "b", paper_log.t[:61], names, paper_log.q[rows],
                    paper_log.qd[rows], paper_log.tau[rows], stamps=stamps)  # fmt: skip
    with pytest.warns(excite.ExciteWarning, match="dropped 1 of 61 samples"):
        read = excite.Measurements.from_bag(bag, robot=paper_robot)
    np.testing.assert_array_equal(read.q, paper_log.q[:60])
    np.testing.assert_allclose(read.t, paper_log.t[:60], rtol=0, atol=1e-9)


def test_repeats_are_dropped_without_velocities_too(tmp_path, paper_robot, paper_log):
    """A bag without velocities (NaN where absent): a stale sample still repeats."""
    names = list(paper_robot.joint_names)
    rows = np.r_[0:40, 39]
    bag = write_bag(tmp_path / "b", paper_log.t[:41], names, paper_log.q[rows], None,
                    paper_log.tau[rows])  # fmt: skip
    with pytest.warns(excite.ExciteWarning, match="dropped 1 of 41 samples"):
        read = excite.Measurements.from_bag(bag, robot=paper_robot)
    assert read.qd_estimated and read.samples == 40


def test_continuous_joints_are_unwrapped(tmp_path):
    t = np.linspace(0.0, 2.0, 200)
    angle = np.c_[3.0 * t, -2.0 * t]  # passes ±π
    wrapped = np.angle(np.exp(1j * angle))
    bag = write_bag(tmp_path / "b", t, ["joint1", "joint2"], wrapped, None, 0 * t[:, None] + [1, 2])
    states = read_joint_states(bag, ["joint1", "joint2"], continuous=["joint1", "joint2"])
    np.testing.assert_allclose(states.position, angle, atol=1e-12)
    plain = read_joint_states(bag, ["joint1", "joint2"], continuous=["joint2"])
    np.testing.assert_array_equal(plain.position[:, 0], wrapped[:, 0])


def test_a_robot_with_continuous_joints_reads_them_unwrapped(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", excite.ExciteWarning)  # no limits in its URDF
        robot = excite.load_robot("double_pendulum_continuous")
    assert robot.joint_types == ("continuous", "continuous")
    t = np.linspace(0.0, 2.0, 200)
    angle = np.c_[3.0 * t, 0.5 * t]
    bag = write_bag(tmp_path / "b", t, list(robot.joint_names), np.angle(np.exp(1j * angle)),
                    None, np.ones((t.size, 2)))  # fmt: skip
    np.testing.assert_allclose(excite.Measurements.from_bag(bag, robot=robot).q, angle, atol=1e-12)


def test_joints_of_two_publishers_merge_when_stamped_alike(tmp_path, paper_robot, paper_log):
    """Two publishers on one topic: joints 1-2 in one message, joint 3 in another."""
    k = paper_log.samples
    t = np.repeat(paper_log.t, 2)
    names = ["joint1", "joint2", "joint3"]

    def write(stamps):
        """Rows alternate: (joint1, joint2), then (joint3) of the same sample."""
        bag = tmp_path / f"split{len(list(tmp_path.iterdir()))}"
        store = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_HUMBLE)
        kind, types = "sensor_msgs/msg/JointState", store.types
        with Ros2Writer(bag, version=9) as writer:
            connection = writer.add_connection("/joint_states", kind, typestore=store)
            for row in range(2 * k):
                sample, half = divmod(row, 2)
                joints = [0, 1] if half == 0 else [2]
                sec, nanosec = divmod(int(stamps[row]), 10**9)
                msg = types[kind](
                    header=types["std_msgs/msg/Header"](
                        stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
                        frame_id=""),
                    name=[names[j] for j in joints],
                    position=paper_log.q[sample, joints], velocity=paper_log.qd[sample, joints],
                    effort=paper_log.tau[sample, joints],
                )  # fmt: skip
                writer.write(connection, int(stamps[row]), store.serialize_cdr(msg, kind))
        return bag

    read = excite.Measurements.from_bag(write(nanoseconds(t)), robot=paper_robot)
    np.testing.assert_array_equal(read.q, paper_log.q)
    apart = nanoseconds(t) + np.tile([0, 100_000], k)  # the second publisher 0.1 ms later
    with pytest.raises(excite.DataError, match="separate messages at different stamps"):
        excite.Measurements.from_bag(write(apart), robot=paper_robot)


def test_a_locked_joint_that_moves_is_announced(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", excite.ExciteWarning)
        robot = excite.load_robot("gautier_khalil_3r", locked_joints={"joint3": 0.0})
    t = np.linspace(0.0, 1.0, 100)
    q = np.c_[np.sin(t), np.cos(t), 0.1 * t]
    bag = write_bag(tmp_path / "b", t, ["joint1", "joint2", "joint3"], q, None,
                    np.ones((t.size, 3)))  # fmt: skip
    with pytest.warns(excite.ExciteWarning, match="locked joint joint3 moves in the bag"):
        read = excite.Measurements.from_bag(bag, robot=robot)
    assert read.n == 2
    rest = np.c_[np.sin(t), np.cos(t), np.full(t.size, 0.3)]
    bag = write_bag(tmp_path / "c", t, ["joint1", "joint2", "joint3"], rest, None,
                    np.ones((t.size, 3)))  # fmt: skip
    with pytest.warns(excite.ExciteWarning, match="joint3 rests at 0.3 in the bag"):
        excite.Measurements.from_bag(bag, robot=robot)


def test_bag_info_lists_topics_joints_and_span(tmp_path, paper_log):
    bag = shuffled_bag(tmp_path, paper_log, "mcap", extra={"/chatter": ["a", "b"]})
    info = bag_info(bag)
    assert [(t.name, t.msgtype, t.count) for t in info.topics] == [
        ("/chatter", "std_msgs/msg/String", 2),
        ("/joint_states", "sensor_msgs/msg/JointState", paper_log.samples),
    ]
    assert info.joint_names == {"/joint_states": ("joint3", "joint1", "joint2", "gripper")}
    assert info.duration == pytest.approx(paper_log.t[-1] - paper_log.t[0], abs=1e-8)
    assert "joint3, joint1, joint2, gripper" in info.table()


# -- bad bags --------------------------------------------------------------------------------


def test_not_a_bag(tmp_path, paper_robot):
    junk = tmp_path / "junk.bag"
    junk.write_text("not a bag")
    with pytest.raises(excite.DataError, match=r"junk\.bag: not a readable ROS bag"):
        excite.Measurements.from_bag(junk, robot=paper_robot)
    with pytest.raises(excite.DataError, match="no such bag"):
        excite.Measurements.from_bag(tmp_path / "absent", robot=paper_robot)


def test_a_missing_topic_lists_the_bags_topics(tmp_path, paper_robot, paper_log):
    bag = shuffled_bag(tmp_path, paper_log, "sqlite3", extra={"/chatter": ["a"]})
    listed = (
        r"no topic /states; the bag's topics: /chatter \(std_msgs/msg/String, 1\); "
        r"/joint_states \(sensor_msgs/msg/JointState"
    )
    with pytest.raises(excite.DataError, match=listed):
        excite.Measurements.from_bag(bag, "/states", robot=paper_robot)
    with pytest.raises(excite.DataError, match="topic /chatter holds std_msgs/msg/String"):
        excite.Measurements.from_bag(bag, "/chatter", robot=paper_robot)


def test_a_robot_joint_missing_from_the_messages(tmp_path, paper_robot, paper_log):
    bag = write_bag(tmp_path / "b", paper_log.t, ["joint1", "joint2"], paper_log.q[:, :2],
                    None, paper_log.tau[:, :2])  # fmt: skip
    with pytest.raises(excite.DataError, match="no message carries joint joint3") as caught:
        excite.Measurements.from_bag(bag, robot=paper_robot)
    assert caught.value.column == "joint3"


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ("nan", r"message 7 \(stamp 1700000000\.285000000 s\): position of joint2 is not finite"),
        ("same stamp", r"message 7 .*: the position of joint1 differs from message 6 of the same"),
        ("short", r"message 7 .*: 3 names but 2 values of effort"),
        ("short position", r"message 7 .*: 3 names but 4 values of position"),
        ("no effort", r"message 7 .*: no effort, where other messages have one"),
    ],
)
def test_a_bad_message_is_named_with_its_index_and_stamp(tmp_path, paper_robot, change, match):
    t = np.arange(20) * 0.005
    q = np.c_[np.sin(t), np.cos(t), t]
    names = ["joint1", "joint2", "joint3"]
    store = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_HUMBLE)
    types, kind = store.types, "sensor_msgs/msg/JointState"
    bag = tmp_path / "bad"
    with Ros2Writer(bag, version=9) as writer:
        connection = writer.add_connection("/joint_states", kind, typestore=store)
        for k in range(t.size):
            stamp = nanoseconds(t[k])
            position, effort = q[k].copy(), np.ones(3)
            if k == 7 and change == "nan":
                position[1] = np.nan
            if k == 7 and change == "same stamp":
                stamp = nanoseconds(t[6])
            if k == 7 and change == "short":
                effort = np.ones(2)
            if k == 7 and change == "short position":
                position = np.r_[position, 0.0]
            if k == 7 and change == "no effort":
                effort = np.array([], dtype=float)
            sec, nanosec = divmod(int(stamp), 10**9)
            msg = types[kind](
                header=types["std_msgs/msg/Header"](
                    stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
                    frame_id="",
                ),
                name=names, position=position, velocity=np.array([], dtype=float), effort=effort,
            )  # fmt: skip
            writer.write(connection, int(nanoseconds(t[k])), store.serialize_cdr(msg, kind))
    with pytest.raises(excite.DataError, match=match) as caught:
        excite.Measurements.from_bag(bag, robot=paper_robot)
    assert caught.value.row == 7


def test_no_efforts_and_a_bad_quantity(tmp_path, paper_robot, paper_log):
    bag = write_bag(tmp_path / "b", paper_log.t, list(paper_robot.joint_names), paper_log.q,
                    None, None)  # fmt: skip
    with pytest.raises(excite.DataError, match="the messages carry no effort"):
        excite.Measurements.from_bag(bag, robot=paper_robot)
    with pytest.raises(excite.OptionError, match="quantity: expected 'torque' or 'current'"):
        excite.Measurements.from_bag(bag, robot=paper_robot, quantity="effort")


def test_without_rosbags_the_error_names_the_extra(tmp_path, paper_robot, monkeypatch):
    monkeypatch.setitem(sys.modules, "rosbags.highlevel", None)
    with pytest.raises(excite.OptionError, match=r'pip install "excite\[ros\]"'):
        excite.Measurements.from_bag(tmp_path, robot=paper_robot)


# -- JointTrajectory out ---------------------------------------------------------------------


def test_the_controllers_quintic_spline_is_the_trajectory(tmp_path, paper_trajectory):
    """The points' q, q̇, q̈ at their times (nanoseconds) make, through scipy's
    piecewise quintic matching them (what joint_trajectory_controller interpolates), the
    trajectory itself, checked densely."""
    path = paper_trajectory.to_joint_trajectory(tmp_path / "traj.yaml")
    goal = yaml.safe_load(path.read_text())["trajectory"]
    assert goal["joint_names"] == list(paper_trajectory.joint_names)
    points = goal["points"]
    assert len(points) == paper_trajectory.segments + 1
    times = np.array([p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"]
                      for p in points])  # fmt: skip
    assert all(0 <= p["time_from_start"]["nanosec"] < 10**9 for p in points)
    np.testing.assert_allclose(times, paper_trajectory.times, rtol=0, atol=5e-10)
    np.testing.assert_array_equal(points[0]["positions"], paper_trajectory.q[0])
    assert times[0] == 0 and not np.any(points[0]["velocities"])  # the rest pose at t = 0
    dense = np.linspace(0.0, paper_trajectory.duration, 20001)
    q, _, qdd = paper_trajectory.sample(dense)
    for j in range(paper_trajectory.n):
        ends = [[p["positions"][j], p["velocities"][j], p["accelerations"][j]] for p in points]
        spline = scipy.interpolate.BPoly.from_derivatives(times, ends)
        span = np.ptp(q[:, j])
        np.testing.assert_allclose(spline(np.clip(dense, 0, times[-1])), q[:, j], rtol=0,
                                   atol=1e-8 * span)  # fmt: skip
        acceleration = spline.derivative(2)(np.clip(dense, 0, times[-1]))
        np.testing.assert_allclose(acceleration, qdd[:, j], rtol=0,
                                   atol=1e-6 * np.abs(qdd[:, j]).max())  # fmt: skip


def test_the_controllers_joints_in_its_order_with_locked_ones(tmp_path, paper_robot, paper_base):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", excite.ExciteWarning)
        robot = excite.load_robot("gautier_khalil_3r", locked_joints={"joint3": 0.25})
    traj = excite.interpolate(robot, [[0.3, -0.2]], [[0.0, 0.0]])
    path = traj.to_joint_trajectory(tmp_path / "t.yaml", joints=["joint3", "joint2", "joint1"])
    goal = yaml.safe_load(path.read_text())["trajectory"]
    assert goal["joint_names"] == ["joint3", "joint2", "joint1"]
    for point, q, qd in zip(goal["points"], traj.q, traj.qd, strict=True):  # the points
        assert point["positions"] == [0.25, float(q[1]), float(q[0])]
        assert point["velocities"][0] == 0.0 and point["velocities"][1:] == [qd[1], qd[0]]
    with pytest.raises(excite.OptionError, match="'wrist' is neither a joint of the trajectory"):
        traj.to_joint_trajectory(tmp_path / "u.yaml", joints=["joint1", "wrist"])
    with pytest.raises(excite.OptionError, match="a joint is named twice"):
        traj.to_joint_trajectory(tmp_path / "u.yaml", joints=["joint1", "joint2", "joint1"])


# -- the command line ------------------------------------------------------------------------


def test_bag_info_and_identify_on_the_command_line(tmp_path, capsys, paper_log):
    bag = shuffled_bag(tmp_path, paper_log, "mcap")
    assert main(["bag-info", str(bag)]) == 0
    out = capsys.readouterr().out
    assert "/joint_states" in out and "sensor_msgs/msg/JointState" in out
    assert f"{paper_log.samples:>8}" in out and "joint3, joint1, joint2, gripper" in out
    csv = paper_log.to_csv(tmp_path / "log.csv")
    fit = ["--friction", "none", "--no-armature", "--no-physical"]
    assert main(["identify", "gautier_khalil_3r", str(csv), *fit]) == 0
    by_csv = capsys.readouterr().out
    assert main(["identify", "gautier_khalil_3r", str(bag), "--topic", "/joint_states",
                 *fit]) == 0  # fmt: skip
    assert capsys.readouterr().out == by_csv  # the same log: the same table, to the digit
    assert main(["identify", "gautier_khalil_3r", str(bag), "--topic", "/tf"]) == 2
    assert "no topic /tf; the bag's topics: /joint_states" in capsys.readouterr().err
    assert main(["identify", "gautier_khalil_3r", str(bag), "--rate", "200"]) == 2
    assert "--rate: " in capsys.readouterr().err


def test_gains_read_a_bags_efforts_as_currents(tmp_path, capsys, paper_robot, paper_trajectory):
    from excite.identification.simulation import Payload

    gains = [40.0, 25.0, 12.0]
    payload = Payload("link3", 2.0, (0.05, 0.02, 0.1))
    bags, csvs = [], []
    for name, extra in (("unloaded", {}), ("loaded", {"payload": payload})):
        log = excite.simulate(paper_robot, paper_trajectory, rate=500.0, gains=gains, **extra)
        log = log.select(~log.repeated())
        names = list(paper_robot.joint_names)
        bags.append(str(write_bag(tmp_path / name, log.t, names, log.q, log.qd, log.current)))
        csvs.append(str(log.to_csv(tmp_path / f"{name}.csv")))
    found = []
    for paths in (bags, csvs):
        out_json = tmp_path / "gains.json"
        assert main(["gains", "gautier_khalil_3r", *paths, "--payload-mass", "2",
                     "--payload-link", "link3", "--out", str(out_json)]) == 0  # fmt: skip
        found.append(json.loads(out_json.read_text())["gains"])
    # the same logs: the CSV route's gains (1e-9: the clocks agree to the nanosecond)
    np.testing.assert_allclose(found[0], found[1], rtol=1e-9)
    np.testing.assert_allclose(found[0], gains, rtol=2e-5)  # the filtered model: 4e-6


def test_export_a_goal_on_the_command_line(tmp_path, capsys, paper_trajectory):
    path = tmp_path / "t.json"
    paper_trajectory.to_json(path)
    goal = tmp_path / "traj.yaml"
    assert main(["export", str(path), "--ros", str(goal), "--joints", "joint2,joint1,joint3"]) == 0
    assert "the first is the rest pose" in capsys.readouterr().out
    document = yaml.safe_load(goal.read_text())["trajectory"]
    assert document["joint_names"] == ["joint2", "joint1", "joint3"]
    assert document["points"][-1]["positions"][1] == float(paper_trajectory.q[-1, 0])
    assert main(["export", str(path), "--ros", str(goal), "--joints", "joint1,hand"]) == 2
    assert "'hand' is neither a joint of the trajectory nor locked" in capsys.readouterr().err


def test_only_the_robots_joints_are_checked(tmp_path, paper_robot, paper_log):
    """NaN where the robot has no joint (a gripper without an effort interface) is not its
    business; a velocity that is NaN on every joint (ros2_control's broadcaster for a
    missing interface) is absent, so estimated."""
    k = paper_log.samples
    names = ["joint1", "joint2", "joint3", "gripper"]
    nan = np.full((k, 1), np.nan)
    bag = write_bag(tmp_path / "b", paper_log.t, names, np.hstack([paper_log.q, 0 * nan + 0.04]),
                    np.full((k, 4), np.nan), np.hstack([paper_log.tau, nan]))  # fmt: skip
    read = excite.Measurements.from_bag(bag, robot=paper_robot)
    assert read.qd_estimated
    np.testing.assert_array_equal(read.tau, paper_log.tau)


def test_a_locked_joint_of_another_publisher_is_announced(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", excite.ExciteWarning)
        robot = excite.load_robot("gautier_khalil_3r", locked_joints={"joint3": 0.0})
    t = np.linspace(0.0, 1.0, 50)
    store = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_HUMBLE)
    kind, types = "sensor_msgs/msg/JointState", store.types
    bag = tmp_path / "two"
    with Ros2Writer(bag, version=9) as writer:
        connection = writer.add_connection("/joint_states", kind, typestore=store)
        for k, stamp in enumerate(nanoseconds(t)):
            for joints, q in ((["joint1", "joint2"], [np.sin(t[k]), t[k]]), (["joint3"], [t[k]])):
                sec, nanosec = divmod(int(stamp) + len(joints), 10**9)  # stamps apart
                msg = types[kind](
                    header=types["std_msgs/msg/Header"](
                        stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
                        frame_id=""),
                    name=joints, position=np.array(q), velocity=np.array([], dtype=float),
                    effort=np.ones(len(joints)),
                )  # fmt: skip
                writer.write(connection, int(stamp), store.serialize_cdr(msg, kind))
    with pytest.warns(excite.ExciteWarning, match="locked joint joint3 moves in the bag"):
        read = excite.Measurements.from_bag(bag, robot=robot)
    assert read.samples == t.size


@pytest.mark.parametrize("storage", STORAGES)
def test_a_bag_with_other_topics_and_an_empty_one(tmp_path, paper_robot, paper_log, storage):
    bag = shuffled_bag(tmp_path, paper_log, storage, extra={"/chatter": ["a", "b", "c"]})
    read = excite.Measurements.from_bag(bag, robot=paper_robot)
    np.testing.assert_array_equal(read.q, paper_log.q)
    empty = write_bag(tmp_path / f"empty_{storage}", paper_log.t[:0], ["joint1"],
                      paper_log.q[:0], None, None, storage=storage)  # fmt: skip
    with pytest.raises(excite.DataError, match=r"/joint_states carries none of the joints "
                       r"joint1, joint2, joint3 \(0 messages\)"):  # fmt: skip
        excite.Measurements.from_bag(empty, robot=paper_robot)
    info = bag_info(empty)
    assert info.duration == 0 and info.topics[0].count == 0


@pytest.mark.parametrize(
    "make",
    [
        lambda d: (d / "text.mcap", (d / "text.mcap").write_text("not a bag")),
        lambda d: (d / "nometadata", (d / "nometadata").mkdir()),
        lambda d: (d / "log.csv", (d / "log.csv").write_text("t,q1\n0,1\n")),
        lambda d: (d / "x.db3", (d / "x.db3").write_bytes(b"\x00" * 64)),
    ],
    ids=["mcap of text", "folder without metadata", "csv", "db3 of zeros"],
)
def test_what_is_not_a_bag_is_a_data_error(tmp_path, paper_robot, make):
    path = make(tmp_path)[0]
    with pytest.raises(excite.DataError, match="not a readable ROS bag: expected a ROS 2 bag"):
        excite.Measurements.from_bag(path, robot=paper_robot)
    with pytest.raises(excite.DataError, match="not a readable ROS bag"):
        bag_info(path)


def test_the_goal_is_a_joint_trajectory_message(tmp_path, paper_trajectory):
    """The YAML's fields build ROS 2's trajectory_msgs/msg/JointTrajectory (rosbags'
    typestore of its definitions) and serialize: the field names and types are ROS's."""
    goal = yaml.safe_load(paper_trajectory.to_joint_trajectory(tmp_path / "t.yaml").read_text())
    store = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_HUMBLE)
    types = store.types
    point_type = types["trajectory_msgs/msg/JointTrajectoryPoint"]
    points = [
        point_type(
            positions=np.array(p["positions"]), velocities=np.array(p["velocities"]),
            accelerations=np.array(p["accelerations"]), effort=np.array([], dtype=float),
            time_from_start=types["builtin_interfaces/msg/Duration"](**p["time_from_start"]),
        )
        for p in goal["trajectory"]["points"]
    ]  # fmt: skip
    header = types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id=""
    )
    message = types["trajectory_msgs/msg/JointTrajectory"](
        header=header, joint_names=goal["trajectory"]["joint_names"], points=points
    )
    raw = store.serialize_cdr(message, "trajectory_msgs/msg/JointTrajectory")
    back = store.deserialize_cdr(raw, "trajectory_msgs/msg/JointTrajectory")
    assert back.joint_names == list(paper_trajectory.joint_names)
    np.testing.assert_array_equal(back.points[-1].positions, paper_trajectory.q[-1])


def test_a_goal_too_long_for_one_argument_is_announced(tmp_path, paper_trajectory, monkeypatch):
    import excite.ros.goal

    monkeypatch.setattr(excite.ros.goal, "ARGUMENT_BYTES", 1000)
    with pytest.warns(excite.ExciteWarning, match="more than one command-line argument"):
        paper_trajectory.to_joint_trajectory(tmp_path / "t.yaml")


def test_gains_refuse_a_bags_efforts_as_torques(tmp_path, capsys, paper_log):
    bag = shuffled_bag(tmp_path, paper_log, "sqlite3")
    argv = ["gains", "gautier_khalil_3r", str(bag), str(bag), "--payload-mass", "2",
            "--payload-link", "link3", "--effort", "torque"]  # fmt: skip
    assert main(argv) == 2
    assert "--effort: this command reads a bag's efforts as currents" in capsys.readouterr().err


def test_flags_of_the_other_kind_of_log_or_goal_are_refused(tmp_path, capsys, paper_log,
                                                             paper_trajectory):  # fmt: skip
    csv = paper_log.to_csv(tmp_path / "log.csv")
    assert main(["identify", "gautier_khalil_3r", str(csv), "--topic", "/joint_states"]) == 2
    assert "the flag is for bags" in capsys.readouterr().err
    path = tmp_path / "t.json"
    paper_trajectory.to_json(path)
    assert main(["export", str(path), "--csv", str(tmp_path / "t.csv"), "--joints", "joint1"]) == 2
    assert "--joints: the controller's joints are for --ros" in capsys.readouterr().err
    with pytest.raises(excite.OptionError, match="'joint3' moves in the trajectory and is left"):
        paper_trajectory.to_joint_trajectory(tmp_path / "g.yaml", joints=["joint1", "joint2"])
    goal = yaml.safe_load(paper_trajectory.to_joint_trajectory(tmp_path / "g.yaml").read_text())
    assert goal["trajectory"]["points"][-1]["accelerations"] == [0.0, 0.0, 0.0]  # at rest
