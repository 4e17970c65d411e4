"""``python -m excite.benchmarks peer``: excite's UR10 design against a peer's published one,
on excite's yardstick (issue 19).

The peer: the UR10 example of FIGAROH (Nguyen et al., Humanoids 2023), the "frozen optimal
training waypoints" of ``examples/ur10/data/truth/train_waypoints.json`` in
``thanhndv212/figaroh-examples`` (commit 98345176771fc29980a6b68806449b5439c8c05d,
Apache-2.0): 13 waypoints chosen by IPOPT
for the condition number of FIGAROH's base regressor (61.7 on its own scaling), within a
joint box, 2 s apart. The path between them is a rest-to-rest quintic: every waypoint is
at rest in velocity and acceleration. That is what the file's own samples of the path
(``train.csv`` beside it, 100 Hz) show: :data:`PUBLISHED_SAMPLES`, seven of its rows whose
segments end at every waypoint, are reproduced to rounding by :func:`peer_trajectory`
(tested), in every joint's position, velocity and acceleration.

The yardstick, as the ``dynamic`` benchmark's: the UR10 of example-robot-data (q̈ ≤ 10),
simulated at 1 kHz, 2 % torque noise relative to each joint's peak, 20 draws, identified
with ``identify``'s defaults (the dynamic model, joint terms, physically consistent); the
median relative error of β, and that error times √T (an experiment's information grows
with its length: the error per √s compares paths of different lengths). excite's design is
its default (``model="dynamic"``, collision constraints with the floor, r = b) within the
peer's joint box and its 24 s (``max_duration``), seeds 0-2: designs are chaotic in their
start (see the ``safe`` benchmark), so one seed alone would say little.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from ..errors import ExciteWarning, OptionError
from ..experiment.design import exciting_trajectory
from ..experiment.interpolation import make_trajectory
from ..experiment.torque_criterion import torque_condition
from ..model.base import BaseParameters, base_parameters
from ..model.robot import Robot, load_robot
from ..motion.quintic import coefficients
from ..motion.trajectory import Trajectory
from .dynamic import _errors

__all__ = ["BOX", "INTERVAL", "PUBLISHED_SAMPLES", "WAYPOINTS", "bench_peer", "peer_trajectory"]

#: The peer's 13 waypoints (rad), the UR10's six joints in the URDF's order.
WAYPOINTS = np.array([
    [-2.5132741228718345, -1.4707963267948965, 1.315240771239341, -0.82412966012823, -1.6007963267948966, -0.5099999999999999],  # noqa: E501
    [-0.7261019505813393, -2.280786658589354, 1.670626688937637, -0.6109634237535296, -0.9088629333529477, 0.9291867874604124],  # noqa: E501
    [1.0611062570784904, -2.2807797812894544, 1.6541237099995358, -1.8822690587645547, -1.6176665817972848, 0.929537602510792],  # noqa: E501
    [1.1468330676576437, -2.2807219876963005, 0.8611346074757551, -2.5542677710744144, -1.6175643149230128, -1.2565836133854085],  # noqa: E501
    [1.1477696286386552, -2.2807686394722166, 1.6669722043974715, -2.0361819177274825, -0.2416399944214328, -1.256647224361393],  # noqa: E501
    [-0.6840760589421574, -1.470808557827726, 1.670529874236088, -2.035861559847619, -0.6300450729427165, -1.256187591783555],  # noqa: E501
    [1.103125573619561, -1.470819624609546, 1.6707277276940282, -0.6114673665988571, -0.24120098061144774, 0.9297256729327524],  # noqa: E501
    [0.8274465183100065, -1.4725927231694123, 1.6527155648228369, -2.5004349134131405, -0.34207548043710223, -1.2016330887867506],  # noqa: E501
    [-0.9953360413586593, -2.2801646093506553, 1.1476778154118472, -2.5443284169259153, -1.5991521308658763, -1.2191178923460815],  # noqa: E501
    [0.7912056207408595, -2.2798973043866955, 0.9158083869228285, -2.53424994976349, -1.6039563472616767, -1.235218920439196],  # noqa: E501
    [0.6935375972653117, -2.279562450163391, 1.293058427884573, -0.6583305250160051, -1.1328832743603279, -1.2351219164872007],  # noqa: E501
    [2.4712588506966546, -1.4715992291311961, 0.9434808295515307, -0.6231567428606121, -1.170834407104006, 0.9176642375727977],  # noqa: E501
    [0.6401294248454638, -1.4716611636075223, 0.876042773181192, -1.6236656362101733, -0.8895649933572499, 0.905386137578211],  # noqa: E501
])  # fmt: skip
#: The time between two waypoints (s).
INTERVAL = 2.0
#: The peer's joint box (rad): (low, high), each (6,).
BOX = (
    np.array([-np.pi, -2.3707963267948964, 0.7707963267948965, -2.7707963267948967,
              -1.7707963267948965, -1.5]),
    np.array([np.pi, -1.3707963267948966, 1.7707963267948965, -0.3707963267948966,
              -0.07079632679489656, 1.2]),
)  # fmt: skip
#: Rows of the published samples of the path (``train.csv``), one in every other segment
#: and the last (each waypoint is an end of one of them): t (s), then q (rad), q̇ (rad/s)
#: and q̈ (rad/s²) of the six joints.
PUBLISHED_SAMPLES = np.array([
    [0.31,
     -2.4612360706511915, -1.4943812504176244, 1.3255887339204984, -0.81792278430947329, -1.5806489304671039, -0.46809442516937794,  # noqa: E501
     0.45986935181896943, -0.20842408730243089, 0.091446752669636033, 0.054851245152103149, 0.17804605850382921, 0.37032688028463023,  # noqa: E501
     2.4226749590004877, -1.0980158063651635, 0.4817580404050304, 0.28896628482497555, 0.93797885373271339, 1.9509490161969445],  # noqa: E501
    [2.2,
     -0.71080344832377107, -2.2807865997196668, 1.6704854234379269, -0.62184579998922407, -0.91493029258363123, 0.92918979043724359,  # noqa: E501
     0.21714579723066965, 8.355919378242329e-07, -0.002005111940979307, -0.15446363465383975, -0.086119643285987119, 4.2624028621120695e-05,  # noqa: E501
     1.9301848642726172, 7.4274838917709513e-06, -0.017823217253149379, -1.3730100858119076, -0.76550794031988434, 0.00037888025440996142],  # noqa: E501
    [7.1,
     1.1473885671455579, -2.2807496581183631, 1.3390985430954419, -2.2469771278970407, -0.80146662246741263, -1.2566213427648099,  # noqa: E501
     0.00086055320389625753, -4.2865692726925359e-05, 0.74043883944653754, 0.47603994831124452, 1.2642594623658729, -5.844854771486651e-05,  # noqa: E501
     -0.00034769826420050741, 1.7319471808858788e-05, -0.2991672078571872, -0.19233937305504822, -0.51081190398621334, 2.3615574834289486e-05],  # noqa: E501
    [11.1,
     0.3759612603740724, -1.4708151218334431, 1.670647226439304, -1.191015083237835, -0.39941119159605976, 0.04033631193867504,  # noqa: E501
     1.6421590500691319, -1.0168643307973138e-05, 0.0001817964132443532, 1.3087957020029182, 0.35728696396300885, 2.0085127413266752,  # noqa: E501
     -0.66349860608853817, 4.1085427506962221e-06, -7.345309626034433e-05, -0.52880634424360018, -0.14435836927798285, -0.81152029952592919],  # noqa: E501
    [15.2,
     -0.41671194561743696, -2.0238089898012812, 1.3079969985848718, -2.53039486317082, -1.2001057189537654, -1.2135675163042074,  # noqa: E501
     -1.5748841315537279, -0.69774210966059425, -0.43635261549109616, -0.03792398703503741, -1.0861142259704617, -0.015106870275261905,  # noqa: E501
     1.3124034429614344, 0.58145175805049298, 0.36362717957591073, 0.03160332252919773, 0.90509518830871549, 0.012589058562718233],  # noqa: E501
    [19.2,
     0.72454133463738968, -2.2796687462880367, 1.1733041748816766, -1.2538223872078473, -1.2824207106221324, -1.2351527094217221,  # noqa: E501
     -0.084385172282873372, 0.00028931404893516835, 0.32594403539094741, 1.6207943829818285, 0.40700713498676511, 8.3811414523843515e-05,  # noqa: E501
     0.070320976902394139, -0.00024109504077930548, -0.27162002949245601, -1.3506619858181903, -0.33917261248897068, -6.9842845436535856e-05],  # noqa: E501
    [23.3,
     1.0707549874669962, -1.4716465985154337, 0.89190213874901925, -1.3883765850792158, -0.95571094559469083, 0.90827357068012537,  # noqa: E501
     -1.4215858852006598, -4.8082443605357734e-05, -0.052355113575260182, -0.77673882617134815, 0.21836175142845804, -0.0095320261926724326,  # noqa: E501
     1.8746187497151663, 6.3405420138933728e-05, 0.069039710209134686, 1.0242709795666176, -0.28794956232324287, 0.012569704869458201],  # noqa: E501
])  # fmt: skip

#: The joints the waypoints are for (the URDF's order).
UR10_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
               "wrist_2_joint", "wrist_3_joint")  # fmt: skip
#: excite's seeds.
SEEDS = (0, 1, 2)


def peer_trajectory(robot: Robot) -> Trajectory:
    """The peer's path for ``robot`` (a UR10's six joints): rest-to-rest quintics
    (eq. 28 with zero velocities) of :data:`INTERVAL` s through :data:`WAYPOINTS`.

    Raises
    ------
    OptionError
        ``robot`` does not have the UR10's joints."""
    if tuple(robot.joint_names) != UR10_JOINTS:
        raise OptionError(f"robot: the peer's waypoints are for a UR10's joints "
                          f"{UR10_JOINTS}, got {robot.name}'s {tuple(robot.joint_names)}",
                          argument="robot")  # fmt: skip
    velocities = np.zeros_like(WAYPOINTS)
    durations = np.full(len(WAYPOINTS) - 1, INTERVAL)
    segments = coefficients(WAYPOINTS[:-1], WAYPOINTS[1:], velocities[:-1], velocities[1:],
                            durations)  # fmt: skip
    return make_trajectory(robot, WAYPOINTS, velocities, durations, segments, None, None)


def bench_peer() -> None:
    """The peer's design and excite's (seeds :data:`SEEDS`) on one UR10: each row's design
    seconds, duration, Cond of the torque regressor (unit columns), median error, error per
    √s, its ratio to the peer's and the least clearance (the module's docstring)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("ur10", qdd_max=10.0)
    base = base_parameters(robot)
    truth = base.values(robot)
    boxed = robot.with_limits(q_min=BOX[0], q_max=BOX[1])
    peer = peer_trajectory(robot)
    print(
        "UR10 (qdd_max 10): FIGAROH's published design (13 waypoints, 2 s rest-to-rest "
        "quintics) against excite's default design within its joint box and 24 s; median "
        "relative error of beta over 20 draws of 2 % torque noise, identify's defaults; "
        "per sqrt(s) = error x sqrt(T); ratio = excite / the peer, per sqrt(s)"
    )
    print(f"{'design':<16} {'s':>6} {'T s':>6} {'tCond':>6} {'error':>9} {'per sqrt(s)':>11} "
          f"{'ratio':>6} {'clearance m':>11}")  # fmt: skip
    theirs = _row("peer", robot, base, truth, peer, None, None)
    for seed in SEEDS:
        started = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExciteWarning)  # Cond, or beyond the budget
            traj = exciting_trajectory(boxed, base.count, base=base, seed=seed,
                                       max_duration=peer.duration)  # fmt: skip
        _row(f"excite, seed {seed}", robot, base, truth, traj, time.perf_counter() - started,
             theirs)  # fmt: skip


def _row(
    label: str,
    robot: Robot,
    base: BaseParameters,
    truth: np.ndarray,
    traj: Trajectory,
    seconds: float | None,
    theirs: float | None,
) -> float:
    """Print one design's row; return its error per √s."""
    error = _errors(robot, base, traj, truth, ("tau/dynamic",))["tau/dynamic"]
    per_second = error * float(np.sqrt(traj.duration))
    clearance = traj.clearance(robot).distance
    ratio = "" if theirs is None else f"{per_second / theirs:.2f}x"
    spent = "" if seconds is None else f"{seconds:.1f}"
    cond = torque_condition(robot, base, traj.q, traj.qd, np.diff(traj.times))[0]
    print(f"{label:<16} {spent:>6} {traj.duration:>6.1f} {cond:>6.3g} {error:>9.3g} "
          f"{per_second:>11.4g} {ratio:>6} {clearance:>11.4f}", flush=True)  # fmt: skip
    return per_second
