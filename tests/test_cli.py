"""The excite command: its commands on the paper robot, and its errors."""

from __future__ import annotations

import json
import re
import shlex

import numpy as np
import pytest

import excite
from excite.cli import main


def test_base(capsys):
    assert main(["base", "gautier_khalil_3r"]) == 0
    out = capsys.readouterr().out
    assert "15 base parameters of 30" in out
    assert "ZZR1 = ZZ1 + YY2 + YY3 + 0.4 MZ3 + 0.29 M3" in out


def test_design_export_identify(tmp_path, capsys, paper_robot, paper_base):
    path = tmp_path / "traj.json"
    assert main(["design", "gautier_khalil_3r", "--rows", "20", "--out", str(path)]) == 0
    out, err = capsys.readouterr()
    assert re.search(r"r = 20, Cond\(W\) = [\d.]+", out) and f"wrote {path}" in out
    # long work says what it does: the iterations of section 4, then each stage
    assert re.search(r"section 4, start 1/1: \d+it", err)
    assert "gautier_khalil_3r: section 5, time-optimal quintics and the limits" in err
    document = json.loads(path.read_text())
    assert document["robot"]["source"] == "gautier_khalil_3r"

    csv_path, html = tmp_path / "traj.csv", tmp_path / "replay.html"
    assert main(["export", str(path), "--csv", str(csv_path), "--rate", "200",
                 "--html", str(html), "--fps", "5"]) == 0  # fmt: skip
    assert "excite: building the replay page of gautier_khalil_3r" in capsys.readouterr().err
    assert csv_path.read_text().startswith("t,q1,q2,q3,qd1")
    assert html.stat().st_size > 100_000

    traj = excite.Trajectory.from_json(path)
    log = excite.simulate(paper_robot, traj).to_csv(tmp_path / "log.csv")
    capsys.readouterr()
    assert (
        main(
            ["identify", "gautier_khalil_3r", str(log), "--windows", str(path), "--model", "energy"]
        )
        == 0
    )
    out = capsys.readouterr().out
    estimates = [float(line.split()[1]) for line in out.splitlines()[1:16]]
    np.testing.assert_allclose(estimates, paper_base.values(paper_robot), atol=1e-4)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["base", "puma9000"], "excite: error: unknown robot 'puma9000'"),
        (["export", "missing.json", "--csv", "x.csv"], "excite: error: missing.json: cannot read"),
        (["design", "gautier_khalil_3r", "--rows", "3"], "excite: error: rows: expected"),
        (["frobnicate"], "excite: error: argument command: invalid choice"),
        (
            ["design", "gautier_khalil_3r", "--rows", "many"],
            "excite design: error: argument --rows",
        ),
    ],
)
def test_errors_are_one_line(argv, message, capsys):
    try:
        status = main(argv)
    except SystemExit as exc:  # argparse exits on bad arguments
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err
    assert err.startswith(message)
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


def test_export_needs_an_output(tmp_path, capsys, paper_trajectory):
    path = tmp_path / "t.json"
    paper_trajectory.to_json(path)
    assert main(["export", str(path)]) == 2
    assert "give --csv, --html and/or --ros" in capsys.readouterr().err


def test_console_script_is_installed():
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    beside = Path(sys.executable).parent / "excite"
    command = str(beside) if beside.is_file() else shutil.which("excite")
    assert command is not None, "pip install should put the 'excite' command beside python"
    out = subprocess.run([command, "base", "gautier_khalil_3r"], capture_output=True, text=True)
    assert out.returncode == 0 and "15 base parameters" in out.stdout


def test_identify_options_and_gains(tmp_path, capsys, paper_robot, paper_base, paper_trajectory):
    """The model options on the command line: a current log in its own layout, the gains
    from two logs, then the dynamic model with offsets, armature and WLS."""
    from excite.identification.simulation import Payload

    gains = [40.0, 25.0, 12.0]
    terms = {"FV": [0.5, 0.8, 0.3], "FS": [0.2, 0.4, 0.1]}
    payload = Payload("link3", 2.0, (0.05, 0.02, 0.1))
    paths = []
    for name, extra in (("unloaded", {}), ("loaded", {"payload": payload})):
        log = excite.simulate(paper_robot, paper_trajectory, rate=500.0, friction=terms,
                              gains=gains, **extra)  # fmt: skip
        rows = ["time,mode," + ",".join(f"pos{j}" for j in range(3)) + ","
                + ",".join(f"amps{j}" for j in range(3))]  # fmt: skip
        rows += [f"{float(t)!r},run," + ",".join(repr(float(v)) for v in [*q, *i])
                 for t, q, i in zip(log.t, log.q, log.current, strict=True)]  # fmt: skip
        path = tmp_path / f"{name}.csv"
        path.write_text("\n".join(rows) + "\n")
        paths.append(str(path))
    columns = json.dumps({"t": "time", "q": ["pos0", "pos1", "pos2"],
                          "current": ["amps0", "amps1", "amps2"]})  # fmt: skip
    out_json = tmp_path / "gains.json"
    argv = ["gains", "gautier_khalil_3r", *paths, "--payload-mass", "2", "--payload-link",
            "link3", "--columns", columns, "--out", str(out_json)]  # fmt: skip
    assert main(argv) == 0
    document = json.loads(out_json.read_text())
    # velocities estimated from the positions: the gains to 2e-3
    np.testing.assert_allclose(document["gains"], gains, rtol=2e-3)
    capsys.readouterr()
    assert main(["identify", "gautier_khalil_3r", paths[0], "--columns", columns,
                 "--gains", str(out_json), "--model", "dynamic", "--friction",
                 "viscous,coulomb,offset", "--armature", "--weighted"]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert "FO3" in out and "IA3" in out and "IA1 regrouped: ZZR1 includes 1 IA1" in out
    assert re.search(r"torque residual on this log \d+\.\d+%; per joint", out)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--columns", "{not json"], "--columns: expected a JSON map"),
        (["--columns", '{"t": "time", "q": ["x"], "tau": ["y"]}'], "names column 'time'"),
        (["--windows", "soon"], "--windows: expected a number"),
        (["--gains", "1,two,3"], "--gains: expected a number"),
        (["--cutoff", "fast"], "--cutoff: expected a number"),
        (["--rate", "5000"], "rate: given, but"),
        (["--transmission", "nowhere.json"], "--transmission: cannot read nowhere.json"),
        (["--coulomb-share", "2"], "coulomb_share: expected a share"),
    ],
)
def test_identify_option_errors(tmp_path, capsys, paper_robot, paper_trajectory, extra, message):
    log = excite.simulate(paper_robot, paper_trajectory, rate=100.0).to_csv(tmp_path / "l.csv")
    assert main(["identify", "gautier_khalil_3r", str(log), *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_version(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"excite {excite.__version__}"


def test_robot_options_lock_and_limits(capsys):
    """--lock and the limit flags reach load_robot: a Panda with its fingers locked."""
    argv = ["base", "panda", "--lock", "panda_finger_joint1=0.02", "--lock",
            "panda_finger_joint2=0.02", "--qdd-max", "10"]  # fmt: skip
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.startswith("panda: 7 joints, 43 base parameters of 70")
    assert main(["base", "panda", "--lock", "panda_finger_joint1=0.5"]) == 2
    assert "panda_finger_joint1" in capsys.readouterr().err
    assert main(["base", "panda", "--lock", "panda_finger_joint1=0.02", "--lock",
                 "panda_finger_joint2"]) == 2  # fmt: skip
    assert "give every locked joint a value" in capsys.readouterr().err


def test_round_trip_design_export_simulate_identify_urdf(tmp_path, capsys):
    """The README's round trip: design → export CSV → simulate → identify → URDF, for the
    dynamic model (both defaults)."""
    traj, csv_path, log = tmp_path / "traj.json", tmp_path / "traj.csv", tmp_path / "log.csv"
    estimate, urdf = tmp_path / "estimate.json", tmp_path / "identified.urdf"
    assert main(["design", "gautier_khalil_3r", "--rows", "20", "--out", str(traj)]) == 0
    assert main(["export", str(traj), "--csv", str(csv_path)]) == 0
    assert main(["simulate", str(traj), "--rate", "500", "--friction", "FV=0.5,0.8,0.3;FS=0.2",
                 "--noise-tau", "0.001", "--out", str(log)]) == 0  # fmt: skip
    argv = [
        "identify",
        "gautier_khalil_3r",
        str(log),
        "--out",
        str(estimate),
        "--urdf",
        str(urdf),
    ]  # fmt: skip (the defaults: dynamic model, joint terms, physical)
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert f"wrote {estimate}" in out and f"wrote {urdf}" in out
    document = json.loads(estimate.read_text())
    assert document["names"][15:] == ["FV1", "FV2", "FV3", "FS1", "FS2", "FS3", "FO1", "FO2",
                                      "FO3", "IA3"]  # fmt: skip
    paper_robot = excite.load_robot("gautier_khalil_3r")
    truth = [*excite.base_parameters(paper_robot).values(paper_robot), 0.5, 0.8, 0.3, *[0.2] * 3,
             *[0.0] * 4]  # fmt: skip
    # the inertial parameters are judged by the fit's own σ, which follows from the noise:
    # within 4 σ. FV and FS within 10 % (measured 0.4-2.5 %: the smooth Coulomb term
    # against the simulated sign(q̇)), the absent offsets and IA3 near zero
    error, std = np.subtract(document["estimate"], truth), np.array(document["std"])
    assert np.all(np.abs(error[:15]) < 4 * std[:15]), error / std
    np.testing.assert_allclose(document["estimate"][15:21], truth[15:21], rtol=0.1)
    np.testing.assert_allclose(document["estimate"][21:], 0.0, atol=5e-3)
    robot = excite.load_robot(urdf, qdd_max=5.0)  # a URDF holds no acceleration limits
    assert robot.n == 3


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["design", "gautier_khalil_3r", "--seed", "-1"], "seed: expected an integer >= 0"),
        (["design", "gautier_khalil_3r", "--out", "/missing/dir/t.json"], "--out: cannot write"),
        (["simulate", "t.json", "--out", "/missing/l.csv"], "--out: cannot write"),
        (
            ["identify", "gautier_khalil_3r", "l.csv", "--urdf", "x.urdf", "--no-physical"],
            "add --physical",
        ),
        (
            ["identify", "gautier_khalil_3r", "l.csv", "--urdf", "x.urdf", "--model", "energy"],
            "the energy model's default is unconstrained",
        ),
        (["export", "t.json", "--csv", "/missing/x.csv"], "--csv: cannot write"),
    ],
)
def test_bad_arguments_before_any_work(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_identify_refuses_another_robots_windows(tmp_path, capsys, paper_robot, paper_trajectory):
    """Windows from a trajectory designed for another robot are refused, not fitted."""
    other = excite.load_robot("ur5", qdd_max=10.0)
    ur5_traj = excite.exciting_trajectory(
        other, 36, seed=0, maxiter=30, collisions=False, model="energy"
    )
    path = tmp_path / "ur5.json"
    ur5_traj.to_json(path)
    log = excite.simulate(paper_robot, paper_trajectory, rate=200.0).to_csv(tmp_path / "l.csv")
    assert (
        main(
            ["identify", "gautier_khalil_3r", str(log), "--windows", str(path), "--model", "energy"]
        )
        == 2
    )
    assert "the trajectory was made for 'ur5'" in capsys.readouterr().err
    wide = excite.simulate(other, ur5_traj, rate=50.0).to_csv(tmp_path / "wide.csv")
    assert main(["identify", "gautier_khalil_3r", str(wide), "--model", "dynamic"]) == 2
    assert "the log has 6 joints, the robot 3" in capsys.readouterr().err


def test_hints_name_the_command_line_flags(tmp_path, capsys, paper_robot, paper_trajectory):
    """The out-of-clock hint says --shift on the command line (shift= in Python), and the
    default-acceleration warning says --qdd-max."""
    from excite.cli import as_command_line

    late = excite.simulate(paper_robot, paper_trajectory, rate=100.0)
    shifted = excite.Measurements(late.t + 50.0, late.q, late.qd, late.tau)
    log = shifted.to_csv(tmp_path / "late.csv")
    traj = tmp_path / "traj.json"
    paper_trajectory.to_json(traj)
    assert (
        main(
            ["identify", "gautier_khalil_3r", str(log), "--windows", str(traj), "--model", "energy"]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert "with --shift)" in err and "shift=" not in err
    assert "Pass --qdd-max" in as_command_line(
        "... (full speed in 0.2 s). Pass qdd_max= to load_robot to set them."
    )
    assert as_command_line("lock it with locked_joints=['finger']") == "lock it with --lock finger"
    assert as_command_line("got -1.0; pass qdd_max=").endswith("; pass --qdd-max")


def test_the_readmes_gains_example_runs(tmp_path, monkeypatch, capsys):
    """The README's drive-gains block, line by line: simulated current logs without and
    with a payload give the gains back within 4 σ (σ below 1 %), and identify takes them."""
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    block = re.search(r"<!-- BEGIN gains example.*?```bash\n(.*?)```", readme, re.S)
    assert block is not None, "README.md lost its gains example"
    commands = block.group(1).replace("\\\n", " ").strip().splitlines()
    monkeypatch.chdir(tmp_path)
    for command in commands:
        argv = shlex.split(command)
        assert argv[0] == "excite"
        assert main(argv[1:]) == 0, command
    document = json.loads((tmp_path / "gains.json").read_text())
    gains, std = np.array(document["gains"]), np.array(document["std"])
    assert np.all(std < 0.01 * gains)
    assert np.all(np.abs(gains - [12.0, 10.0, 8.0]) < 4 * std), (gains, std)
    assert "torque residual on this log" in capsys.readouterr().out


@pytest.fixture()
def short_log(tmp_path, paper_robot):
    """A short motion's trajectory JSON and its simulated log, with and without a header."""
    traj = excite.interpolate(paper_robot, [[0.3, 0.2, -0.4]], [[0.0, 0.5, 0.0]])
    log = excite.simulate(paper_robot, traj, rate=100.0).to_csv(tmp_path / "log.csv")
    bare = tmp_path / "bare.csv"
    bare.write_text("".join(log.read_text().splitlines(keepends=True)[1:]))
    traj.to_json(tmp_path / "traj.json")
    return tmp_path / "traj.json", log, bare, traj


def test_hints_name_flags_not_keywords(short_log, capsys):
    """A headerless log's hint names --columns, a missing window names --windows and auto
    (the Python keywords columns= and windows= mean nothing on the command line)."""
    _, log, bare, _ = short_log
    energy = ["--model", "energy"]
    assert main(["identify", "gautier_khalil_3r", str(bare), "--windows", "auto", *energy]) == 2
    err = capsys.readouterr().err
    assert "pass --columns" in err and "columns=" not in err
    assert main(["identify", "gautier_khalil_3r", str(log), *energy]) == 2
    err = capsys.readouterr().err
    assert err.startswith("excite: error: --windows:") and "auto" in err and "--model" in err
    assert "windows=" not in err and "model=" not in err
    # windows without a model: the default is the dynamic model since 0.3, said in flags
    assert main(["identify", "gautier_khalil_3r", str(log), "--windows", "auto"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("excite: error: --windows: given without --model;")
    assert "pass --model energy" in err and "model=" not in err
    assert main(["identify", "gautier_khalil_3r", str(log)]) == 0  # the dynamic model
    assert "dynamic model: Cond" in capsys.readouterr().out


def test_export_refuses_a_rate_that_cannot_resolve_the_motion(tmp_path, short_log, capsys):
    traj_json, _, _, traj = short_log
    csv = tmp_path / "x.csv"
    assert main(["export", str(traj_json), "--csv", str(csv), "--rate", "1e-3"]) == 2
    err = capsys.readouterr().err
    assert "--rate: 0.001 Hz cannot resolve the motion" in err and not csv.exists()
    lowest = re.search(r"give at least ([0-9.e+]+) Hz", err).group(1)
    assert traj.lowest_rate <= float(lowest) < 1.01 * traj.lowest_rate
    # the rate the message gives is accepted
    assert main(["export", str(traj_json), "--csv", str(csv), "--rate", lowest]) == 0
    # each segment gets at least MIN_SAMPLES_PER_SEGMENT samples
    from excite.motion.trajectory import MIN_SAMPLES_PER_SEGMENT

    t = np.loadtxt(csv, delimiter=",", skiprows=1)[:, 0]
    counts = np.histogram(t, bins=traj.times)[0]
    assert counts.min() >= MIN_SAMPLES_PER_SEGMENT


def test_csv_files_end_lines_with_a_newline_only(tmp_path, short_log):
    _, log, _, traj = short_log
    written = [log, traj.to_csv(tmp_path / "traj.csv", rate=100.0)]
    for path in written:
        data = path.read_bytes()
        assert b"\r" not in data and data.endswith(b"\n") and data.count(b"\n") > 10


@pytest.mark.parametrize(
    "argv", [["--help"], ["design"], ["identify", "r", "l.csv", "--model", "x"]]
)
def test_help_and_argument_errors_load_nothing_heavy(argv):
    """The face and the command line are lazy: answering --help or an argument error
    imports neither numpy, scipy nor Pinocchio (python -m excite.benchmarks startup
    times it)."""
    import subprocess
    import sys

    code = (
        "import sys\nfrom excite.cli import main\n"
        f"try:\n    main({argv!r})\nexcept SystemExit:\n    pass\n"
        "print([m for m in ('numpy', 'scipy', 'pinocchio') if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_the_command_lines_models_are_identifys():
    from excite import cli, identification

    assert cli.MODELS == identification.MODELS


def test_implausible_limits_from_the_command_line_are_announced(capsys):
    """--qd-max 1e6 --qdd-max 1e9 would give a design of a few milliseconds: both are
    announced, naming the flags they came from."""
    assert main(["base", "gautier_khalil_3r", "--qd-max", "1e6", "--qdd-max", "1e9"]) == 0
    err = capsys.readouterr().err
    assert "implausible velocity limits (above 100 rad/s or m/s) from --qd-max" in err
    assert "implausible acceleration limits (above 1000 rad/s² or m/s²) from --qdd-max" in err
    assert "qd_max=" not in err and "qdd_max=" not in err


@pytest.mark.parametrize(
    ("payload", "message"),
    [
        ("link3:-2", "--payload: expected a positive mass in kg, got -2"),
        ("link3:nan", "--payload: expected a positive mass in kg, got nan"),
        ("link9:1", "--payload: no link 'link9' in gautier_khalil_3r; links:"),
        ("link3:1:0,0", "--payload: the centre of mass needs X,Y,Z, got '0,0'"),
        ("link3:1:0,0,inf", "--payload: expected a centre of mass of 3 finite numbers"),
        ("link3", "--payload: expected LINK:MASS[:X,Y,Z], got 'link3'"),
    ],
)
def test_simulate_refuses_a_bad_payload(tmp_path, short_log, capsys, payload, message):
    traj_json = short_log[0]
    out = tmp_path / "loaded.csv"
    assert main(["simulate", str(traj_json), "--payload", payload, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"excite: error: {message}") and not out.exists()


def test_simulate_a_payload_off_its_links_origin(tmp_path, short_log, paper_robot):
    """--payload LINK:MASS:X,Y,Z is the point mass simulate(payload=Payload(...)) adds."""
    from excite.identification.simulation import Payload

    traj_json, _, _, traj = short_log
    out = tmp_path / "loaded.csv"
    assert main(["simulate", str(traj_json), "--payload", "link3:1.5:0.1,0,0.05",
                 "--rate", "100", "--out", str(out)]) == 0  # fmt: skip
    expected = excite.simulate(paper_robot, traj, rate=100.0,
                               payload=Payload("link3", 1.5, (0.1, 0.0, 0.05)))  # fmt: skip
    logged = excite.Measurements.from_csv(out)
    np.testing.assert_allclose(logged.tau, expected.tau, rtol=1e-12, atol=1e-12)
    plain = excite.simulate(paper_robot, traj, rate=100.0)
    assert np.abs(logged.tau - plain.tau).max() > 0.1  # the payload moves the torques


#: The UR5 standing upright: its default rest pose, q = 0, lies along the floor.
UR5_UP = [0.0, -1.5708, 0.0, -1.5708, 0.0, 0.0]


@pytest.mark.parametrize(
    ("extra", "expected"),
    [
        ([], {"floor": 0.0, "clearance": 0.02, "obstacles": [], "collisions": True,
              "start": None, "end": None}),
        (["--floor", "none"], {"floor": None, "collisions": True}),
        (["--floor", "-0.1", "--clearance", "0.05"],
         {"floor": -0.1, "clearance": 0.05, "collisions": True}),
        (["--collisions"], {"collisions": True}),
        (["--no-collisions"], {"collisions": False}),
        (["--start", "0,0.5,-0.5", "--end", "0.1,0,0"],
         {"start": [0.0, 0.5, -0.5], "end": [0.1, 0.0, 0.0]}),
    ],
)  # fmt: skip
def test_design_collision_flags_reach_exciting_trajectory(tmp_path, monkeypatch, capsys, extra,
                                                          expected):  # fmt: skip
    import excite.experiment.design as design

    seen = {}

    def fake(robot, rows, **keywords):
        seen.update(keywords, robot=robot)
        return excite.interpolate(robot, [[0.3, 0.2, -0.4]], [[0.0, 0.5, 0.0]])

    monkeypatch.setattr(design, "exciting_trajectory", fake)
    out = tmp_path / "t.json"
    assert main(["design", "gautier_khalil_3r", "--out", str(out), *extra]) == 0
    assert {key: seen[key] for key in expected} == expected
    assert f"wrote {out}" in capsys.readouterr().out


def test_design_takes_repeated_obstacles_and_an_srdf(tmp_path, monkeypatch):
    import excite.experiment.design as design
    from excite.collision.obstacles import Box, Sphere

    seen = {}

    def fake(robot, rows, **keywords):
        seen.update(keywords, robot=robot)
        return excite.interpolate(robot, [[0.3, 0.2, -0.4]], [[0.0, 0.5, 0.0]])

    monkeypatch.setattr(design, "exciting_trajectory", fake)
    srdf = tmp_path / "arm.srdf"
    srdf.write_text("<robot name='arm'/>\n")
    assert main(["design", "gautier_khalil_3r", "--out", str(tmp_path / "t.json"),
                 "--obstacle", "box:0.5,0,0.2,0.1,0.2,0.4", "--obstacle", "sphere:0,0.5,0.5,0.1",
                 "--obstacle", "box:-0.5,0,0.2,0.1,0.1,0.1", "--srdf", str(srdf)]) == 0  # fmt: skip
    box, sphere, other = seen["obstacles"]
    assert box == Box((0.5, 0.0, 0.2), (0.1, 0.2, 0.4), name="box 1")
    assert sphere == Sphere((0.0, 0.5, 0.5), 0.1, name="sphere 1")
    assert other.name == "box 2"
    assert seen["robot"].srdf == srdf.resolve()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--floor", "abc"], "--floor: expected a height in metres or none, got 'abc'"),
        (["--floor", "nan"], "--floor: expected a height in metres or none, got 'nan'"),
        (["--clearance", "-1"], "--clearance: expected a distance in metres > 0, got '-1'"),
        (["--obstacle", "cube:1,2,3"], "--obstacle 'cube:1,2,3': expected box:cx,cy,cz,sx,sy,sz, "
                                       "sphere:cx,cy,cz,r or cylinder:cx,cy,cz,r,length"),
        (["--obstacle", "sphere:0,0,1"], "--obstacle 'sphere:0,0,1': expected box:"),
        (["--obstacle", "box:0,0,0,1,-1,1"],
         "--obstacle 'box:0,0,0,1,-1,1': size: expected positive edge lengths (m)"),
        (["--start", "0,zero,0"], "--start: expected a number, got 'zero'"),
        (["--start", "0,0"], "--start: expected shape (3,)"),
        (["--no-collisions", "--obstacle", "sphere:0,0,1,0.1"], "--no-collisions: keeps clear"),
    ],
)  # fmt: skip
def test_bad_collision_flags_are_one_line(tmp_path, capsys, extra, message):
    out = tmp_path / "t.json"
    assert main(["design", "gautier_khalil_3r", "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"excite: error: {message}"), err
    assert len(err.strip().splitlines()) == 1 and not out.exists()


def test_collision_hints_name_the_flags():
    from excite.cli import as_command_line

    said = ("ur5: the start pose is -0.039 m from contact between wrist_2_link and floor, "
            "closer than the required 0.02 m; move it (start=, end=), the floor (floor=) or "
            "the obstacle")  # fmt: skip
    assert as_command_line(said).endswith("move it (--start, --end), the floor (--floor) or the "
                                          "obstacle")  # fmt: skip
    assert as_command_line("not checked (collisions=False)") == "not checked (--no-collisions)"
    assert as_command_line("srdf: /x.srdf: no such file") == "--srdf: /x.srdf: no such file"


def test_check_a_robot_without_collision_geometry(short_log, capsys):
    """The paper robot: limits and torques checked, the clearance said not checked (exit 0);
    limits tightened in the file: exit status 1, saying which."""
    traj_json = short_log[0]
    assert main(["check", str(traj_json)]) == 0
    out = capsys.readouterr().out
    assert re.search(r"joint\s+q\s+qd\s+qdd\njoint1 ", out)
    assert re.search(r"peak \|tau\| \(N·m or N; its ratio to tau_max\): [\d.]+ \(0\.\d+\), ", out)
    assert "clearance: not checked, the robot has no collision geometry" in out
    assert out.strip().endswith("ok: within the limits and clear")
    document = json.loads(traj_json.read_text())
    document["robot"]["limits"].update(qd_max=[0.1] * 3, tau_max=[0.5] * 3)
    traj_json.write_text(json.dumps(document))
    assert main(["check", str(traj_json)]) == 1
    assert capsys.readouterr().out.strip().endswith("not ok: outside the limits, above tau_max")


def test_check_says_the_error_a_log_will_give(tmp_path, capsys, paper_robot, paper_base,
                                              paper_trajectory):  # fmt: skip
    """--noise SHARE,POSITION,RATE: expected_dynamic_error's figures, for torque noise that
    share of each joint's peak along the path."""
    from excite.experiment.precision import NoiseModel, expected_dynamic_error

    paper_trajectory.to_json(tmp_path / "traj.json")
    assert main(["check", str(tmp_path / "traj.json"), "--noise", "0.02,1e-4,500"]) == 0
    out = capsys.readouterr().out
    peak = paper_trajectory.peak_torques(paper_robot).peak
    noise = NoiseModel(torque=0.02 * peak, position=np.full(3, 1e-4), rate=500.0, window=1.0)
    found = expected_dynamic_error(paper_robot, paper_base, paper_trajectory, noise)
    said = (f"torque noise {found.torque:.3g}, position noise {found.position:.3g} (bias "
            f"{found.bias:.3g}), both {found.total:.3g}")  # fmt: skip
    assert said in out and "of a 500 Hz log" in out, out
    assert found.summary() in out


def test_check_says_when_a_log_of_the_motion_cannot_be_fitted(tmp_path, capsys, paper_robot):
    """A motion that excites one joint only: the fit's error said, the verdict still given."""
    excite.interpolate(paper_robot, [[0.05, 0.0, 0.0]], [[0.0] * 3]).to_json(tmp_path / "t.json")
    assert main(["check", str(tmp_path / "t.json"), "--noise", "0.02,1e-4"]) == 0
    out = capsys.readouterr().out
    assert "expected error: not computed: the observation matrix is rank-deficient" in out, out
    assert out.strip().endswith("ok: within the limits and clear")


@pytest.mark.parametrize("value", ["0.02", "0.02,1e-4,1000,5", "0.02,-1e-4", "a,1e-4", "0.02,inf"])
def test_bad_noise_values_are_one_line(short_log, capsys, value):
    assert main(["check", str(short_log[0]), "--noise", value]) == 2
    err = capsys.readouterr().err
    assert err.startswith("excite: error: --noise: expected"), err
    assert len(err.strip().splitlines()) == 1


def test_check_a_ur5_motion_through_an_obstacle(tmp_path, capsys, ur5):
    """The UR5 leaning forward through a sphere: exit status 1, the pair named; against the
    trajectory's own surroundings unless flags replace them, field by field."""
    import dataclasses

    from excite.collision.obstacles import Sphere, environment

    traj = excite.interpolate(ur5, [[0.0, -0.8, 0.0, -1.5708, 0.0, 0.0]], np.zeros((1, 6)),
                              start=UR5_UP, end=UR5_UP)  # fmt: skip
    path = tmp_path / "ur5.json"
    traj.to_json(path)
    sphere = "sphere:0.43,0.05,0.53,0.05"  # on the forearm's way
    assert main(["check", str(path), "--obstacle", sphere]) == 1
    out = capsys.readouterr().out
    assert "surroundings: floor at z = 0 m, sphere 1, clearance 0.02 m" in out
    assert re.search(r"least clearance (about )?-?[\d.e-]+ m at t = [\d.]+ s, "
                     r"forearm_link - sphere 1: COLLISION", out)  # fmt: skip
    assert out.strip().endswith("not clear")
    kept = environment([Sphere((0.43, 0.05, 0.53), 0.05, name="post")], floor=0.0)
    dataclasses.replace(traj, environment=kept).to_json(path)
    assert main(["check", str(path), "--floor", "none", "--clearance", "0.01"]) == 1
    out = capsys.readouterr().out
    assert "surroundings: no floor, post, clearance 0.01 m" in out
    assert "forearm_link - post: COLLISION" in out


def test_identify_a_motor_side_log_without_a_time_column(tmp_path, capsys, paper_robot,
                                                         paper_trajectory):  # fmt: skip
    """A log as the TX40 writes it: motor angles and torques, no time column; the
    transmission file gives the gears, the coupling and the encoder offsets."""
    transmission = excite.Transmission.from_ratios([10.0, -20.0, 15.0], {(2, 1): 15.0})
    offsets = [0.0, 0.1, -0.1]
    friction = {"FV": [0.05, 0.02, 0.01], "FS": [0.02, 0.03, 0.01]}
    motor = excite.simulate(paper_robot, paper_trajectory, rate=500.0, transmission=transmission,
                            friction=friction)  # fmt: skip
    q = motor.q - transmission.motor_positions(np.array(offsets))  # the encoders' own zeros
    rows = ["m1,m2,m3,t1,t2,t3"] + [",".join(repr(float(v)) for v in [*a, *b])
                                    for a, b in zip(q, motor.torques, strict=True)]  # fmt: skip
    log = tmp_path / "motor.csv"
    log.write_text("\n".join(rows) + "\n")
    spec = tmp_path / "tx.json"
    spec.write_text(json.dumps({"ratios": [10, -20, 15], "coupling": [[2, 1, 15]],
                                "offsets": offsets}))  # fmt: skip
    columns = json.dumps({"q": ["m1", "m2", "m3"], "tau": ["t1", "t2", "t3"]})
    out = tmp_path / "estimate.json"
    argv = ["identify", "gautier_khalil_3r", str(log), "--columns", columns, "--rate", "500",
            "--transmission", str(spec), "--friction", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    document = json.loads(out.read_text())
    assert document["transmission"]["matrix"] == transmission.matrix.tolist()
    estimate = dict(zip(document["names"], document["estimate"], strict=True))
    # velocities estimated from the angles, smooth Coulomb against the simulated sign(u)
    assert estimate["FVm1"] == pytest.approx(0.05, rel=0.05)
    assert estimate["FSm3"] == pytest.approx(0.01, rel=0.1)
    base = excite.base_parameters(paper_robot)
    truth = dict(zip(base.names, base.values(paper_robot), strict=True))
    assert estimate["ZZR1"] == pytest.approx(truth["ZZR1"], rel=1e-2)


def test_gains_of_motor_side_logs_from_the_command_line(tmp_path, capsys, paper_robot,
                                                        paper_trajectory):  # fmt: skip
    from excite.identification.simulation import Payload

    transmission = excite.Transmission.from_ratios([10.0, -20.0, 15.0], {(2, 1): 15.0})
    spec = tmp_path / "tx.json"
    spec.write_text(json.dumps(transmission.to_dict()))
    paths = []
    for name, extra in (("unloaded", {}), ("loaded", {"payload": Payload("link3", 2.0)})):
        log = excite.simulate(paper_robot, paper_trajectory, rate=500.0, gains=[0.4, 0.25, 0.12],
                              transmission=transmission, **extra)  # fmt: skip
        paths.append(str(log.to_csv(tmp_path / f"{name}.csv")))
    out = tmp_path / "gains.json"
    assert main(["gains", "gautier_khalil_3r", *paths, "--payload-mass", "2", "--payload-link",
                 "link3", "--transmission", str(spec), "--out", str(out)]) == 0  # fmt: skip
    np.testing.assert_allclose(json.loads(out.read_text())["gains"], [0.4, 0.25, 0.12],
                               rtol=2e-3)  # fmt: skip
