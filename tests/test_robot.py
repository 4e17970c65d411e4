"""load_robot: sources, joints, limits, metadata and bad input."""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin
import pytest

import excite
from excite import paper
from excite.physical import pseudo_inertias
from excite.robot import robots_dir, shipped_robots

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


def test_generated_urdf_matches_the_script(tmp_path, paper_robot):
    """The URDF is the generating script's output (the script is the source of truth)."""
    import importlib.util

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
    regenerated = excite.load_robot(tmp_path / "gautier_khalil_3r.urdf")
    np.testing.assert_allclose(
        regenerated.standard_parameters, paper_robot.standard_parameters, rtol=1e-6, atol=1e-8
    )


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


def test_implausible_velocity_limits_are_announced(tmp_path):
    limit = '<limit lower="-1" upper="1" velocity="1000" effort="10"/>'
    path = urdf(tmp_path, joint(limit=limit) + joint("j2", "link1", "link2"))
    with pytest.warns(excite.ExciteWarning, match=r"joints \['j1'\] have velocity limits above"):
        excite.load_robot(path, qdd_max=1.0)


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
