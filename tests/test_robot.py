"""load_robot: sources, joints, limits, metadata and bad input."""

from __future__ import annotations

import re
import warnings
import xml.etree.ElementTree as ElementTree

import numpy as np
import pinocchio as pin
import pytest

import excite
from excite.model import paper
from excite.model.physical import pseudo_inertias
from excite.model.robot import robots_dir, shipped_robots

from conftest import PANDA_FINGERS


def urdf(tmp_path, joints: str, name: str = "arm.urdf") -> str:
    """A two-link URDF around the given joint elements (parent base, child link1...)."""
    link = """<link name="{0}"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>"""
    links = "".join(link.format(f"link{i}") for i in (1, 2))
    path = tmp_path / name
    path.write_text(f'<robot name="arm"><link name="base"/>{links}{joints}</robot>')
    return str(path)


def joint(name="j1", parent="base", child="link1", kind="revolute", limit=None, extra=""):
    if limit is None:
        limit = '<limit lower="-1" upper="1" velocity="2" effort="10"/>'
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
        f'<child link="{child}"/><axis xyz="0 0 1"/>{limit}{extra}</joint>'
    )


TWO_JOINTS = joint() + joint("j2", "link1", "link2")


# -- the paper robot ---------------------------------------------------------------


def test_paper_robot_structure(paper_robot):
    assert paper_robot.n == 3
    assert paper_robot.joint_names == ("joint1", "joint2", "joint3")
    assert paper_robot.joint_types == ("revolute",) * 3
    assert paper_robot.parameter_names[:10] == (
        "XX1",
        "XY1",
        "XZ1",
        "YY1",
        "YZ1",
        "ZZ1",
        "MX1",
        "MY1",
        "MZ1",
        "M1",
    )
    assert paper_robot.parameter_names[-1] == "M3"
    np.testing.assert_allclose(paper_robot.model.gravity.linear, [0, 0, -9.81])


def test_paper_robot_frames_are_table_1(paper_robot):
    """Frame j relative to frame j-1: Rot(x, alpha) Trans(x, d) Rot(z, theta) Trans(z, r)."""
    model = paper_robot.model
    data = model.createData()
    theta = np.array([0.3, -0.7, 1.1])
    pin.forwardKinematics(model, data, paper_robot.configuration(theta))
    table_1 = [(0.0, 0.0, 0.0), (-np.pi / 2, 0.0, 0.0), (0.0, 0.5, 0.2)]
    for j, (alpha, d, r) in enumerate(table_1, start=1):
        ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta[j - 1]), np.sin(theta[j - 1])
        expected = np.array(
            [
                [ct, -st, 0, d],
                [ca * st, ca * ct, -sa, -r * sa],
                [sa * st, sa * ct, ca, r * ca],
                [0, 0, 0, 1],
            ]
        )  # Khalil & Kleinfinger (1986)
        np.testing.assert_allclose(data.liMi[j].homogeneous, expected, atol=1e-15)


def test_paper_robot_limits_and_metadata(paper_robot):
    limits = paper_robot.limits
    np.testing.assert_allclose(np.degrees(limits.q_max), [160, 110, 135])
    np.testing.assert_allclose(limits.q_min, -limits.q_max)
    np.testing.assert_allclose(limits.qd_max, [2.0, 2.0, 2.0])
    np.testing.assert_allclose(limits.qdd_max, [5.0, 5.0, 5.0])  # from the .toml
    assert paper_robot.reference_values == paper.TABLE_6
    assert "Table 6" in paper_robot.reference_source


def test_paper_robot_inertias_are_physically_consistent(paper_robot):
    """Every link's pseudo-inertia is at least the generator's margin (1e-3) above 0."""
    for pseudo in pseudo_inertias(paper_robot.standard_parameters):
        assert np.linalg.eigvalsh(pseudo).min() > 1e-3 - 1e-7


def test_standard_parameters_are_inertia_about_the_joint_frame(ur5):
    """Paper order from the URDF inertial: I_origin = I_com + m (c.c 1 - c c^T)."""
    x = ur5.standard_parameters.reshape(ur5.n, 10)
    for j in range(ur5.n):
        inertia = ur5.model.inertias[j + 1]
        c, m = inertia.lever, inertia.mass
        about_origin = inertia.inertia + m * (c @ c * np.eye(3) - np.outer(c, c))
        xx, xy, xz, yy, yz, zz, mx, my, mz, mass = x[j]
        np.testing.assert_allclose(
            [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]], about_origin, atol=1e-12
        )
        np.testing.assert_allclose([mx, my, mz, mass], [*(m * c), m], atol=1e-12)


def test_shipped_robot_is_packaged():
    folder = robots_dir()
    assert (folder / "gautier_khalil_3r.urdf").is_file()
    assert (folder / "gautier_khalil_3r.toml").is_file()
    assert "gautier_khalil_3r" in shipped_robots()


def test_visual_model_is_kept(paper_robot):
    assert paper_robot.visual_model is not None
    assert paper_robot.visual_model.ngeoms >= 5
    assert "<robot" in paper_robot.urdf


# -- example-robot-data, continuous and locked joints ---------------------------------


def test_locked_fingers_reduce_model_and_visuals(panda):
    assert panda.n == 7
    assert not set(PANDA_FINGERS) & set(panda.joint_names)
    assert panda.locked_joints == {name: 0.0 for name in PANDA_FINGERS}
    assert panda.visual_model is not None
    parents = {g.parentJoint for g in panda.visual_model.geometryObjects}
    assert max(parents) < panda.model.njoints


def test_continuous_joints_speak_one_angle(pendulum):
    assert pendulum.joint_types == ("continuous", "continuous")
    assert pendulum.model.nq == 4 and pendulum.n == 2
    np.testing.assert_allclose(pendulum.limits.q_min, [-np.pi, -np.pi])
    q = np.array([[0.3, -2.0], [3.0, 1.0]])
    config = pendulum.configuration(q)
    np.testing.assert_allclose(config[0], [np.cos(0.3), np.sin(0.3), np.cos(-2.0), np.sin(-2.0)])
    np.testing.assert_allclose(pendulum.coordinates(config), q, atol=1e-15)


def test_summary_says_continuous_joints_are_limited_to_one_turn(pendulum, paper_robot):
    turn = "continuous joints ['joint1', 'joint2'] are limited to [-π, π], one turn about 0"
    assert turn in pendulum.summary()
    assert pendulum.summary().startswith("double_pendulum_continuous: 2 joints: joint1 (continu")
    wider = excite.load_robot("double_pendulum_continuous", q_min=-2 * np.pi, q_max=2 * np.pi,
                              qd_max=3.0, qdd_max=10.0, tau_max=5.0)  # fmt: skip
    assert "continuous joints" not in wider.summary()
    np.testing.assert_array_equal(wider.limits.q_max, [2 * np.pi, 2 * np.pi])
    assert "continuous" not in paper_robot.summary()
    assert "joint3 (revolute)" in paper_robot.summary()


def test_zero_placeholder_limits_load_as_unlimited_with_a_warning():
    with pytest.warns(excite.ExciteWarning, match=r"read as 'no limit'.*joint1: velocity=0"):
        robot = excite.load_robot("double_pendulum_continuous", qdd_max=1.0)
    assert np.isinf(robot.limits.qd_max).all()
    with pytest.raises(excite.LimitError, match=r"joint 'joint1' has no finite qd_max.*qd_max="):
        robot.limits.require_finite("qd_max")


def test_default_acceleration_rule_is_announced():
    with pytest.warns(excite.ExciteWarning, match=r"qdd_max = qd_max / 0.2 s.*Pass qdd_max="):
        robot = excite.load_robot("ur5")
    np.testing.assert_allclose(robot.limits.qdd_max, robot.limits.qd_max / 0.2)


def test_mimic_joint_is_refused():
    with pytest.raises(excite.RobotError, match=r"panda_finger_joint2' mimics.*locked_joints"):
        excite.load_robot("panda", qdd_max=1.0)


def test_floating_base_is_refused(tmp_path):
    with pytest.raises(excite.RobotError, match="floating base"):
        excite.load_robot("so100")
    path = urdf(tmp_path, joint(kind="floating", limit="") + joint("j2", "link1", "link2"))
    with pytest.raises(excite.RobotError, match="'j1' is floating"):
        excite.load_robot(path, qdd_max=1.0)


# -- limits ----------------------------------------------------------------------------


def test_with_limits_returns_a_new_robot(paper_robot):
    before = paper_robot.limits.qd_max.copy()
    faster = paper_robot.with_limits(qd_max={"joint2": 3.0})
    np.testing.assert_array_equal(paper_robot.limits.qd_max, before)
    np.testing.assert_allclose(faster.limits.qd_max, [2.0, 3.0, 2.0])
    assert faster.model is paper_robot.model
    safer = paper_robot.with_limits(scale=0.5)
    np.testing.assert_allclose(safer.limits.q_range, 0.5 * paper_robot.limits.q_range)
    np.testing.assert_allclose(safer.limits.qdd_max, 0.5 * paper_robot.limits.qdd_max)
    with pytest.raises(excite.OptionError, match=r"scale: expected a number in \(0, 1\]"):
        paper_robot.with_limits(scale=1.5)
    with pytest.raises(excite.OptionError, match="unknown limit 'qd'"):
        paper_robot.with_limits(qd=1.0)


def test_keywords_override_urdf_and_metadata():
    robot = excite.load_robot("gautier_khalil_3r", qdd_max=[1, 2, 3], q_min=-1.0)
    np.testing.assert_allclose(robot.limits.qdd_max, [1, 2, 3])
    np.testing.assert_allclose(robot.limits.q_min, [-1, -1, -1])
    np.testing.assert_allclose(np.degrees(robot.limits.q_max), [160, 110, 135])


def test_array_limits_are_read_only(paper_robot):
    with pytest.raises(ValueError, match="read-only"):
        paper_robot.limits.qd_max[0] = 10.0


# -- bad input -------------------------------------------------------------------------


def test_missing_file(tmp_path):
    with pytest.raises(excite.RobotError, match=re.escape(f"{tmp_path}/nothing.urdf: no such")):
        excite.load_robot(tmp_path / "nothing.urdf")


def test_unknown_name():
    with pytest.raises(excite.RobotError, match=r"unknown robot 'puma9000'.*gautier_khalil_3r"):
        excite.load_robot("puma9000")


def test_malformed_urdf(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text("<robot name='x'><link name='a'></robot")
    with pytest.raises(excite.RobotError, match=r"broken\.urdf: malformed URDF"):
        excite.load_robot(path)


INERTIAL = ('<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" '
            'iyz="0" izz="0.01"/></inertial>')  # fmt: skip


def lined_urdf(tmp_path, joint_element: str, links: str = "", root: str = '<robot name="arm">'):
    """A URDF with one element per line: base (line 2), link1 (3), the joint (4)."""
    text = "\n".join([root, '<link name="base"/>', f'<link name="link1">{INERTIAL}</link>',
                      joint_element, links, "</robot>"])  # fmt: skip
    path = tmp_path / "lined.urdf"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("joint_element", "extra", "match", "joint"),
    [
        ('<joint type="fixed"><parent link="base"/><child link="link1"/></joint>', "",
         r"line 4: malformed URDF: <joint> has no 'name' attribute; a URDF <joint> has 'name', "
         r"'type', <parent>, <child>", None),
        ('<joint name="j1"><parent link="base"/><child link="link1"/></joint>', "",
         "line 4: malformed URDF: joint 'j1' has no 'type' attribute", "j1"),
        ('<joint name="j1" type="fixed"><child link="link1"/></joint>', "",
         "line 4: malformed URDF: joint 'j1' has no <parent>", "j1"),
        ('<joint name="j1" type="fixed"><parent link="base"/></joint>', "",
         "line 4: malformed URDF: joint 'j1' has no <child>", "j1"),
        ('<joint name="j1" type="fixed"><parent/><child link="link1"/></joint>', "",
         "line 4: malformed URDF: the <parent> of joint 'j1' has no 'link' attribute", "j1"),
        ('<joint name="j1" type="hinge"><parent link="base"/><child link="link1"/></joint>', "",
         "line 4: malformed URDF: joint 'j1' has type 'hinge'; URDF's joint types are", "j1"),
        ('<joint name="j1" type="fixed"><parent link="base"/><child link="link9"/></joint>', "",
         "line 4: malformed URDF: joint 'j1' has child link 'link9', not a <link>", "j1"),
        (joint(limit='<limit lower="-1" upper="1" velocity="fast" effort="10"/>'), "",
         "line 4: malformed URDF: the <limit> of joint 'j1': velocity='fast' is not a finite "
         "number", "j1"),
        (joint(limit='<limit lower="nan" upper="1" velocity="2" effort="10"/>'), "",
         "line 4: malformed URDF: the <limit> of joint 'j1': lower='nan' is not a finite "
         "number", "j1"),
        (joint().replace('<axis xyz="0 0 1"/>', '<axis xyz="0 1"/>'), "",
         "line 4: malformed URDF: the <axis> of joint 'j1': xyz='0 1' is not 3 finite "
         "numbers", "j1"),
        (joint(), '<link name="link2"><inertial><mass value="1"/><inertia ixx="1"/></inertial>'
         "</link>", "line 5: malformed URDF: the <inertia> of the <inertial> of link 'link2' has "
         "no 'ixy' attribute", None),
        (joint(), '<link name="link2"><inertial><mass value="1"/></inertial></link>',
         r"line 5: .*the <inertial> of link 'link2' has no <inertia>", None),
        (joint(), "<link/>", "line 5: malformed URDF: <link> has no 'name' attribute", None),
        (joint(), '<link name="link1"/>', "line 5: malformed URDF: a second <link name='link1'>",
         None),
        (joint(), '<link name="orphan"/>', r"line 1: malformed URDF: links \['base', 'orphan'\] "
         "have no parent joint; a URDF is a tree with one root link", None),
        (joint(), '<link name="link2"/><joint name="j1" type="fixed"><parent link="link1"/>'
         '<child link="link2"/></joint>', r"line 5: malformed URDF: a second <joint name='j1'> "
         r"\(the first is on line 4\)", "j1"),
        (joint(), '<joint name="j2" type="fixed"><parent link="base"/><child link="link1"/>'
         "</joint>", "line 5: malformed URDF: link 'link1' is the child of joint 'j2' and of "
         "joint 'j1'; in a URDF's tree each link has one parent joint", "j2"),
        (joint(), '<joint name="j2" type="fixed"><parent link="link1"/><child link="base"/>'
         "</joint>", "line 1: malformed URDF: every link has a parent joint, so the joints "
         "form a loop", None),
    ],
)  # fmt: skip
def test_what_a_urdf_lacks_is_named(tmp_path, joint_element, extra, match, joint):
    """Element, attribute, file and line, instead of the parser's KeyError text."""
    path = lined_urdf(tmp_path, joint_element, extra)
    with pytest.raises(excite.RobotError, match=f"^{re.escape(str(path))}: {match}") as error:
        excite.load_robot(path, qdd_max=1.0)
    assert (error.value.path, error.value.joint) == (str(path), joint)


@pytest.mark.parametrize(
    ("root", "match"),
    [
        ("<foo>", r"line 1: not a URDF: the root element <foo> is not <robot>"),
        ("<robot>", r"line 1: not a URDF: the root element <robot> has no 'name' attribute"),
    ],
)
def test_xml_that_is_not_a_urdf(tmp_path, root, match):
    path = lined_urdf(tmp_path, joint(), root=root)
    path.write_text(path.read_text().replace("</robot>", f"</{root.strip('<>')}>"))
    with pytest.raises(excite.RobotError, match=f"^{re.escape(str(path))}: {match}"):
        excite.load_robot(path, qdd_max=1.0)


@pytest.mark.parametrize("kind", ["revolute", "prismatic", "continuous"])
@pytest.mark.parametrize("axis", ["0 0 0", "0 0 1e200", "0 0 1e-170"])
def test_an_axis_pinocchio_cannot_normalise_is_refused(tmp_path, kind, axis):
    """Pinocchio turns these into wrong joints (a zero axis, or one it leaves unnormalised)."""
    element = joint(kind=kind).replace('xyz="0 0 1"', f'xyz="{axis}"')
    path = lined_urdf(tmp_path, element)
    with pytest.raises(excite.RobotError, match=re.escape(
            f"{path}: line 4: joint 'j1' ({kind}) has axis xyz='{axis}', which Pinocchio cannot "
            "normalise")) as error:  # fmt: skip
        excite.load_robot(path, qdd_max=1.0)
    assert error.value.joint == "j1"


@pytest.mark.parametrize("kind", ["revolute", "prismatic", "continuous"])
def test_a_non_unit_axis_is_normalised(tmp_path, kind):
    """Pinocchio normalises the axis, as URDF intends: xyz="0 2 0" is the joint of "0 1 0"."""
    robots = []
    for k, axis in enumerate(("0 1 0", "0 2 0", "0 1e-150 0")):
        element = joint(kind=kind).replace('xyz="0 0 1"', f'xyz="{axis}"')
        path = urdf(tmp_path, element + joint("j2", "link1", "link2"), f"axis{k}.urdf")
        robots.append(excite.load_robot(path, qdd_max=1.0))
    q, qd, qdd = np.array([[0.7, 0.2], [-0.4, 0.5]]), np.full((2, 2), 0.3), np.full((2, 2), -1.0)
    unit = robots[0].inverse_dynamics(q, qd, qdd)
    assert np.abs(unit).min() > 0.01  # gravity and inertia about the axis
    for other in robots[1:]:
        np.testing.assert_allclose(other.inverse_dynamics(q, qd, qdd), unit, rtol=1e-12)


@pytest.mark.parametrize(
    ("limit", "match"),
    [
        ("", "joint 'j1' is revolute but has no <limit>"),
        ('<limit lower="-1" upper="1"/>', r"joint 'j1': <limit> lacks \['effort', 'velocity'\]"),
    ],
)
def test_joint_without_limits(tmp_path, limit, match):
    path = urdf(tmp_path, joint(limit=limit) + joint("j2", "link1", "link2"))
    with pytest.raises(excite.RobotError, match=match):
        excite.load_robot(path, qdd_max=1.0)


def test_huge_velocity_limit_loads_as_unlimited(tmp_path):
    limit = '<limit lower="-1" upper="1" velocity="1.79769e308" effort="1e301"/>'
    path = urdf(tmp_path, joint(limit=limit) + joint("j2", "link1", "link2"))
    robot = excite.load_robot(path, qdd_max=1.0)
    assert np.isinf(robot.limits.qd_max[0]) and np.isinf(robot.limits.tau_max[0])
    assert robot.limits.qd_max[1] == 2.0
    with pytest.raises(excite.LimitError, match="joint 'j1' has no finite tau_max"):
        robot.limits.require_finite("tau_max")


@pytest.mark.parametrize(
    ("limit", "match"),
    [
        ('<limit lower="1" upper="1" velocity="2" effort="1"/>', "'j1': zero position range"),
        ('<limit lower="1" upper="-1" velocity="2" effort="1"/>', "'j1': inverted position"),
    ],
)
def test_zero_or_inverted_urdf_range(tmp_path, limit, match):
    path = urdf(tmp_path, joint(limit=limit) + joint("j2", "link1", "link2"))
    with pytest.raises(excite.LimitError, match=match) as error:
        excite.load_robot(path, qdd_max=1.0)
    assert error.value.joint == "j1" and error.value.value == 1.0


@pytest.mark.parametrize(
    ("keywords", "error", "match"),
    [
        ({"qd_max": 0.0}, excite.LimitError, "joint 'joint1': qd_max must be positive"),
        ({"qdd_max": [1.0, -1.0, 1.0]}, excite.LimitError, "'joint2': qdd_max must be positive"),
        ({"q_min": 3.0}, excite.LimitError, "'joint1': inverted position range"),
        ({"qdd_max": [1.0, 2.0]}, excite.OptionError, r"qdd_max: expected a scalar or 3 values"),
        ({"tau_max": {"elbow": 1.0}}, excite.OptionError, "tau_max: unknown joint 'elbow'"),
        ({"locked_joints": ["elbow"]}, excite.RobotError, "no movable joint 'elbow'"),
        ({"locked_joints": "joint1"}, excite.OptionError, "locked_joints: expected a sequence"),
    ],
)
def test_bad_keywords(keywords, error, match):
    with pytest.raises(error, match=match):
        excite.load_robot("gautier_khalil_3r", **keywords)


def test_limit_errors_carry_their_joint_and_value():
    with pytest.raises(excite.LimitError) as error:
        excite.load_robot("gautier_khalil_3r", qdd_max={"joint2": -1.0})
    assert (error.value.joint, error.value.value) == ("joint2", -1.0)
    robot = excite.load_robot("gautier_khalil_3r", tau_max={"joint3": np.inf})
    with pytest.raises(excite.LimitError) as error:
        robot.limits.require_finite("tau_max")
    assert error.value.joint == "joint3" and np.isinf(error.value.value)


def test_load_arguments_give_the_same_robot_from_any_folder(tmp_path, monkeypatch):
    """A relative URDF path, locked joints and limit keywords are recorded resolved."""
    import shutil

    here = tmp_path / "here"
    here.mkdir()
    shutil.copy(robots_dir() / "gautier_khalil_3r.urdf", here / "arm.urdf")
    monkeypatch.chdir(here)
    robot = excite.load_robot(
        "arm.urdf", locked_joints={"joint3": 0.3}, qdd_max=[4.0, 6.0], qd_max={"joint1": 1.5}
    )
    arguments = robot.load_arguments()
    assert arguments["source"] == str(here / "arm.urdf")
    assert arguments["locked_joints"] == {"joint3": 0.3}
    assert arguments["qdd_max"] == {"joint1": 4.0, "joint2": 6.0}
    assert arguments["qd_max"] == {"joint1": 1.5}
    monkeypatch.chdir(tmp_path)
    again = excite.load_robot(**arguments)
    assert again.joint_names == ("joint1", "joint2")
    np.testing.assert_array_equal(again.standard_parameters, robot.standard_parameters)
    for name in ("q_min", "q_max", "qd_max", "qdd_max", "tau_max"):
        np.testing.assert_array_equal(getattr(again.limits, name), getattr(robot.limits, name))


@pytest.mark.parametrize(
    ("locked", "error", "match"),
    [
        (5, excite.OptionError, "locked_joints: expected a sequence of joint names"),
        ([3], excite.OptionError, "locked_joints: expected joint names, got 3"),
        ({"joint3": "abc"}, excite.OptionError, r"locked_joints\['joint3'\]: expected a position"),
        ({"joint3": np.nan}, excite.LimitError, r"'joint3'\]: nan is outside the joint's range"),
        ({"joint3": 5.0}, excite.LimitError, r"'joint3'\]: 5 is outside the joint's range"),
    ],
)
def test_bad_locked_joints(locked, error, match):
    with pytest.raises(error, match=match) as raised:
        excite.load_robot("gautier_khalil_3r", locked_joints=locked)
    if error is excite.LimitError:
        assert raised.value.joint == "joint3"


def test_locking_a_joint_of_a_robot_with_metadata():
    """robots/NAME.toml lists every joint; the locked one's limits are dropped."""
    robot = excite.load_robot("gautier_khalil_3r", locked_joints={"joint3": 0.5})
    assert robot.joint_names == ("joint1", "joint2")
    np.testing.assert_array_equal(robot.limits.qdd_max, [5.0, 5.0])  # from the .toml
    assert robot.locked_joints == {"joint3": 0.5}


def test_nan_limit_is_a_limit_error_naming_the_joint():
    for value in (np.nan, [1.0, np.nan, 1.0], {"joint2": np.nan}):
        with pytest.raises(excite.LimitError, match="NaN given for joint 'joint") as error:
            excite.load_robot("gautier_khalil_3r", qd_max=value)
        assert error.value.joint in ("joint1", "joint2")


def test_package_dirs_are_searched_first(tmp_path):
    robot = excite.load_robot("gautier_khalil_3r", package_dirs=[tmp_path])
    assert robot.package_dirs[0] == str(tmp_path.resolve())
    with pytest.raises(excite.OptionError, match=r"package_dirs: .* is not a folder"):
        excite.load_robot("gautier_khalil_3r", package_dirs=[tmp_path / "none"])
    with pytest.raises(excite.OptionError, match="package_dirs: expected a sequence"):
        excite.load_robot("gautier_khalil_3r", package_dirs=str(tmp_path))


def test_every_error_is_an_excite_error():
    for cls in (excite.RobotError, excite.LimitError, excite.DataError, excite.OptionError):
        assert issubclass(cls, excite.ExciteError)
    assert not issubclass(excite.ExciteError, ValueError)


def test_configuration_rejects_wrong_width(paper_robot):
    with pytest.raises(excite.OptionError, match=r"q: expected shape \(3,\)"):
        paper_robot.configuration(np.zeros(4))


def _non_inertial(text: str) -> list[tuple[str, str, object]]:
    """Every element's attributes but the ``<inertial>``s, numbers read as floats (a
    writer may spell -0.0 or 1e-05 differently), in document order."""
    root = ElementTree.fromstring(text)
    for link in root.iter("link"):
        for inertial in link.findall("inertial"):
            link.remove(inertial)
    out: list[tuple[str, str, object]] = []
    for element in root.iter():
        for key, value in sorted(element.attrib.items()):
            try:
                out.append((element.tag, key, tuple(float(v) for v in value.split())))
            except ValueError:
                out.append((element.tag, key, value))
    return out


def test_generated_urdf_matches_the_script(tmp_path, paper_robot):
    """The shipped URDF is the generating script's output (the script is the source of
    truth), to what a semidefinite fit can promise across solver versions.

    The fit's solution is unique (a ridge of 1e-6) but only the base parameters are
    well determined: within the solver's tolerance (1e-8 on the objective) the
    parameters that only the ridge pins down move by up to sqrt(1e-8 / 1e-6) = 0.1, so
    standard parameters are not compared. What both the shipped and the regenerated fit
    must satisfy is: every pseudo-inertia at least the script's margin (to the solver's
    feasibility tolerance), base parameters at the distance from Table 6 that
    robots/README.md reports (to its 4 decimals), the same objective (to twice the
    solver's gap: each is within it of the optimum), and everything but the inertials
    (geometry, joints, limits) identical.
    """
    import importlib.util

    import clarabel

    settings = clarabel.DefaultSettings()  # cvxpy's CLARABEL defaults
    script = robots_dir() / "make_gautier_khalil_3r.py"
    if not script.is_file():  # the wheel ships the script too; a checkout has it in place
        pytest.fail(f"{script} is missing")
    spec = importlib.util.spec_from_file_location("make_gk3r", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    (tmp_path / "gautier_khalil_3r.toml").write_text(
        (robots_dir() / "gautier_khalil_3r.toml").read_text()
    )
    module.HERE = robots_dir()
    assert module.main(["--out", str(tmp_path)]) == 0
    shipped_text = (robots_dir() / "gautier_khalil_3r.urdf").read_text()
    assert _non_inertial((tmp_path / "gautier_khalil_3r.urdf").read_text()) == _non_inertial(
        shipped_text
    )
    regenerated = excite.load_robot(tmp_path / "gautier_khalil_3r.urdf")

    readme = (robots_dir() / "README.md").read_text()
    reported = float(re.search(r"\|\|beta_URDF - X\|\| / \|\|X\|\| = ([0-9.]+)\.", readme)[1])
    assert 0.04 < reported < 0.06  # "about 5 %": Table 6's link 3 is not a rigid body
    base = excite.base_parameters(paper_robot)
    target = np.array([paper.TABLE_6[name] for name in base.names])
    objective = {}
    for label, robot in (("shipped", paper_robot), ("regenerated", regenerated)):
        x = robot.standard_parameters
        for pseudo in pseudo_inertias(x):
            slack = settings.tol_feas * max(1.0, np.linalg.norm(pseudo, 2))
            assert np.linalg.eigvalsh(pseudo).min() >= module.MARGIN - slack, label
        beta = base.matrix @ x
        distance = np.linalg.norm(beta - target) / np.linalg.norm(target)
        assert abs(distance - reported) <= 0.5e-4, (label, distance)
        objective[label] = np.sum((beta - target) ** 2) + module.RIDGE * np.sum(x**2)
    gap = settings.tol_gap_abs + settings.tol_gap_rel * objective["shipped"]
    assert abs(objective["regenerated"] - objective["shipped"]) <= 2 * gap, objective


ROUND = 'ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"'


def _inertial_urdf(tmp_path, mass="1", inertia=ROUND):
    link = (f'<link name="link1"><inertial><mass value="{mass}"/><inertia {inertia}/>'
            "</inertial></link><link name=\"tool0\"/>")  # fmt: skip
    fixed = '<joint name="tool" type="fixed"><parent link="link1"/><child link="tool0"/></joint>'
    path = tmp_path / "one.urdf"
    path.write_text(f'<robot name="one"><link name="base"/>{link}{joint()}{fixed}</robot>')
    return str(path)


@pytest.mark.parametrize(
    ("mass", "inertia", "match"),
    [
        ("-5", None, "link 'link1' has mass -5"),
        (
            "1",
            'ixx="0.01" ixy="0.05" ixz="0" iyy="0.01" iyz="0" izz="0.01"',
            "positive semidefinite",
        ),
    ],
)
def test_impossible_inertials_are_refused(tmp_path, mass, inertia, match):
    path = _inertial_urdf(tmp_path, mass, *([inertia] if inertia else []))
    with pytest.raises(excite.RobotError, match=match):
        excite.load_robot(path, qdd_max=1.0)


def test_massless_frames_load_and_bent_inertias_are_announced(tmp_path):
    assert excite.load_robot(_inertial_urdf(tmp_path), qdd_max=1.0).n == 1  # tool0: no mass
    bent = 'ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.05"'
    with pytest.warns(excite.ExciteWarning, match=r"links \['link1'\] break the triangle"):
        excite.load_robot(_inertial_urdf(tmp_path, "1", bent), qdd_max=1.0)


def implausible(what: str, source: str, values: str) -> str:
    """The pattern of the warning on implausible limits (velocity or acceleration)."""
    return (rf"implausible {what} limits \(above [0-9]+ rad/s.*\) from {re.escape(source)}: "
            rf"{re.escape(values)}; probably placeholders.*\(pass q")  # fmt: skip


def test_implausible_limits_from_the_urdf_or_the_metadata_are_announced(tmp_path):
    limit = '<limit lower="-1" upper="1" velocity="1000" effort="10"/>'
    path = urdf(tmp_path, joint(limit=limit) + joint("j2", "link1", "link2"))
    with pytest.warns(
        excite.ExciteWarning, match=implausible("velocity", "the URDF", "{'j1': 1000}")
    ):
        robot = excite.load_robot(path, qdd_max=1.0)
    assert robot.limits.qd_max[0] == 1000.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the URDF's value is not in use: nothing to say
        excite.load_robot(path, qd_max=2.0, qdd_max=1.0)
    metadata = tmp_path / "arm.toml"
    metadata.write_text("[limits]\nqdd_max = {j1 = 5000.0, j2 = 10.0}\nqd_max = [2.0, 300.0]\n")
    with pytest.warns(excite.ExciteWarning) as record:
        excite.load_robot(path)
    where = f"{metadata} [limits]"
    messages = [str(w.message) for w in record]
    assert len(messages) == 2, messages
    assert re.search(implausible("velocity", where, "{'j2': 300}"), messages[0])
    assert re.search(implausible("acceleration", where, "{'j1': 5000}"), messages[1])


@pytest.mark.parametrize(
    ("keywords", "what", "source", "values"),
    [
        ({"qd_max": 1e6, "qdd_max": 5.0}, "velocity", "qd_max= given to load_robot",
         "{'joint1': 1e+06, 'joint2': 1e+06, 'joint3': 1e+06}"),
        ({"qdd_max": {"joint2": 1e9}}, "acceleration", "qdd_max= given to load_robot",
         "{'joint2': 1e+09}"),
    ],
)  # fmt: skip
def test_implausible_limits_given_as_keywords_are_announced(keywords, what, source, values):
    """excite --qd-max 1e6 --qdd-max 1e9 passes these keywords: a 0.00 s design otherwise."""
    with pytest.warns(excite.ExciteWarning, match=implausible(what, source, values)):
        excite.load_robot("gautier_khalil_3r", **keywords)


def test_with_limits_announces_the_implausible_limits_it_raises(paper_robot):
    source = "qd_max= given to Robot.with_limits"
    with pytest.warns(
        excite.ExciteWarning, match=implausible("velocity", source, "{'joint1': 500}")
    ):
        fast = paper_robot.with_limits(qd_max={"joint1": 500.0, "joint2": 100.0})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # at the thresholds, or lowered: nothing to say
        paper_robot.with_limits(qd_max=100.0, qdd_max=1000.0)
        fast.with_limits(scale=0.5)
        fast.with_limits(qd_max={"joint1": 400.0})
    source = "qdd_max= given to Robot.with_limits"
    with pytest.warns(
        excite.ExciteWarning, match=implausible("acceleration", source, "{'joint3': 1001}")
    ):
        paper_robot.with_limits(qdd_max={"joint3": 1001.0})
    # a limit given where there was none (inf, a URDF placeholder) is announced too
    unlimited = paper_robot.with_limits(qd_max=np.inf)
    with pytest.warns(
        excite.ExciteWarning,
        match=implausible(
            "velocity",
            "qd_max= given to Robot.with_limits",
            "{'joint1': 1e+06, 'joint2': 1e+06, 'joint3': 1e+06}",
        ),
    ):
        unlimited.with_limits(qd_max=1e6)


def test_moving_links_with_geometry_and_no_inertial_are_announced(tmp_path):
    """A link that a joint moves, with a <visual> or <collision> and no <inertial>, is
    massless in the model; one welded to the base, or a frame without geometry, is not
    worth a word."""
    box = '<geometry><box size="0.1 0.1 0.1"/></geometry>'
    links = (f'<link name="base"><visual>{box}</visual></link>'
             f'<link name="pedestal"><collision>{box}</collision></link>'
             f'<link name="link1"><visual>{box}</visual></link>'
             f'<link name="flange"><collision>{box}</collision></link><link name="tool0"/>'
             f'<link name="link2">{INERTIAL}<visual>{box}</visual></link>')  # fmt: skip
    fixed = '<joint name="{0}" type="fixed"><parent link="{1}"/><child link="{2}"/></joint>'
    joints = (fixed.format("f0", "base", "pedestal") + joint(parent="pedestal")
              + fixed.format("f1", "link1", "flange") + fixed.format("f2", "flange", "tool0")
              + joint("j2", "flange", "link2"))  # fmt: skip
    path = tmp_path / "bare.urdf"
    path.write_text(f'<robot name="bare">{links}{joints}</robot>')
    match = (re.escape(f"{path}: links ['link1', 'flange'] have <visual> or <collision> geometry "
             "but no <inertial>, so the model takes them as massless"))  # fmt: skip
    contact = "pedestal-flange"  # their boxes overlap at rest: announced too
    with (
        pytest.warns(excite.ExciteWarning, match=contact),
        pytest.warns(excite.ExciteWarning, match=match),
    ):
        robot = excite.load_robot(path, qdd_max=1.0)
    assert robot.standard_parameters[9] == 0.0 and robot.standard_parameters[19] == 1.0


@pytest.mark.parametrize(
    ("name", "keywords"),
    [
        ("gautier_khalil_3r", {}),  # base_link: visuals, no inertial, welded to the world
        ("ur5", {"qdd_max": 10.0}),
        ("ur10", {"qdd_max": 10.0}),
        ("xarm7", {"qdd_max": 10.0}),
        ("kinova", {"qdd_max": 10.0}),
        ("panda", {"locked_joints": PANDA_FINGERS, "qdd_max": 10.0}),
        ("double_pendulum_continuous", {"qd_max": 3.0, "qdd_max": 10.0, "tau_max": 5.0}),
    ],
)
def test_the_robots_the_suite_loads_load_without_a_word(name, keywords):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        excite.load_robot(name, **keywords)


def test_missing_meshes_warn_with_the_ways_to_find_them(tmp_path):
    visual = ('<visual><geometry><mesh filename="package://nowhere/arm.stl"/></geometry>'
              "</visual>")  # fmt: skip
    link = (f'<link name="link1"><inertial><mass value="1"/><inertia {ROUND}/></inertial>'
            f"{visual}</link>")  # fmt: skip
    path = tmp_path / "meshes.urdf"
    path.write_text(f'<robot name="m"><link name="base"/>{link}{joint()}</robot>')
    with pytest.warns(excite.ExciteWarning, match="package_dirs=.*--package-dir.*ROS_PACKAGE_PATH"):
        robot = excite.load_robot(path, qdd_max=1.0)
    assert robot.visual_model is None
