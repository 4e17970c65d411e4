"""One robot in one environment: the pairs to keep apart, on capsules and on meshes.

A :class:`Scene` holds two Pinocchio geometry models with the same objects and pairs:

* ``meshes``: the robot's collision geometry as the URDF gives it (coal meshes and
  primitives) — the model a trajectory is checked against;
* ``capsules``: one capsule fitted around each of those geometries — the model a design
  optimises on. Mesh-mesh distances give no penetration depth and their closest points
  jump between triangles; capsule distances are signed, smooth in the pose, and cheap
  (a few µs for all pairs of a 7-DOF arm against ~10 ms on the meshes).

Each capsule contains its geometry (it is fitted around every vertex, see
:func:`fit_capsule`), so a capsule distance is a lower bound of the mesh distance: a pose
whose capsules keep the clearance keeps it on the meshes too.

Both models end with the environment's obstacles, fixed in the base frame: the floor as a
coal ``Halfspace`` (the solid below the plane), then the boxes, spheres and cylinders.
Pairs: the robot's own pairs of :attr:`Robot.collision_model <excite.model.robot.Robot>`,
then each robot geometry with the floor (except those on the base and on the first
moving bodies, which may touch it) and with each obstacle.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from ..errors import CollisionError
from ..model.collision import CONTACT, body_name
from ..model.limits import rest_position
from ..model.robot import Robot
from .obstacles import Environment

__all__ = ["CAPSULE_SLACK", "Scene", "build_scene", "fit_capsule"]

#: A pair whose capsules are nearer than this (m) beyond their required distance at
#: the rest pose is held, on the capsules, at its rest distance less this. More than the
#: checks' screening margin (2 DELTA + 1 mm of excite.collision.clearance): a pair that
#: keeps its rest distance (the UR5's wrist 2 and its flange box, at a fixed distance) is
#: then never read back, which was measured to make every pose of a UR5 read all its
#: distances (about 2 iterations a second in the first optimisation at r = 36).
CAPSULE_SLACK = 0.015
#: A pair held at its rest distance may come this much nearer (m).
HOLD_TOLERANCE = 1e-3


def fit_capsule(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The ends a, b and radius R of a capsule that contains every point, of small
    volume: about each principal axis of the points, for radii from the smallest that
    holds them (about the centre of their projection's bounding box) up to 3 times it,
    the shortest segment that keeps every point within R of it; the smallest volume wins.
    A set that no segment suits (a compact one) gets the sphere about its bounding box's
    centre."""
    points = np.asarray(points, dtype=float)
    centre0 = points.mean(axis=0)
    _, _, axes = np.linalg.svd(points - centre0, full_matrices=False)
    best: tuple[float, np.ndarray, np.ndarray, float] | None = None
    for axis in axes:
        t = (points - centre0) @ axis
        other = axes[0] if abs(axis @ axes[0]) < 0.9 else axes[1]
        e1 = np.cross(axis, other)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(axis, e1)
        u, w = (points - centre0) @ e1, (points - centre0) @ e2
        cu, cw = 0.5 * (u.max() + u.min()), 0.5 * (w.max() + w.min())
        centre = centre0 + cu * e1 + cw * e2
        rho = np.hypot(u - cu, w - cw)
        for radius in rho.max() * np.linspace(1.0, 3.0, 41):
            slack = np.sqrt(np.maximum(radius**2 - rho**2, 0.0))
            low, high = np.min(t + slack), np.max(t - slack)
            if low > high:
                continue
            volume = np.pi * radius**2 * (high - low) + 4 / 3 * np.pi * radius**3
            if best is None or volume < best[0]:
                best = (volume, centre + low * axis, centre + high * axis, float(radius))
    sphere_centre = 0.5 * (points.max(axis=0) + points.min(axis=0))
    sphere = float(np.linalg.norm(points - sphere_centre, axis=1).max())
    if best is None or 4 / 3 * np.pi * sphere**3 <= best[0]:
        return sphere_centre, sphere_centre.copy(), sphere
    return best[1], best[2], best[3]


def _points(geometry: object) -> np.ndarray:
    """Points whose capsule contains the geometry (its vertices, or a primitive's own)."""
    if isinstance(geometry, coal.Box):
        h = np.asarray(geometry.halfSide)
        return np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
    if isinstance(geometry, coal.Sphere):
        return np.zeros((1, 3))  # the sphere: radius added by the caller
    if isinstance(geometry, (coal.Cylinder, coal.Capsule)):
        h = geometry.halfLength
        return np.array([[0.0, 0.0, -h], [0.0, 0.0, h]])  # and the radius
    return np.asarray(geometry.vertices(), dtype=float)  # type: ignore[attr-defined]


def _capsule(geometry: object) -> tuple[np.ndarray, np.ndarray, float]:
    """Ends and radius, in the geometry's frame."""
    if isinstance(geometry, (coal.Sphere, coal.Cylinder, coal.Capsule)):
        pts = _points(geometry)
        return pts[0], pts[-1], float(geometry.radius)  # a cylinder's rims are within R
    return fit_capsule(_points(geometry))


@dataclass(frozen=True, eq=False)
class Scene:
    """A robot's collision geometry and its surroundings, built by :func:`build_scene`.

    Attributes
    ----------
    robot, environment
        What the scene was built from.
    meshes, capsules
        Geometry models with the same objects and pairs (see the module's docstring).
    pairs
        ``(name, name)`` of each pair, in the models' order: link names, or an obstacle's
        name (``"floor"`` for the floor).
    with_environment
        (P,) whether each pair is a body against the floor or an obstacle (a body moving
        by δ closes on it by δ; two moving bodies close by 2δ).
    required
        (P,) the least distance each pair must keep: the clearance; a pair of the robot's
        own bodies already closer than that at a rest pose is held at its distance there
        (so a robot that rests with two links 1.4 cm apart, as the UR5's wrists do, keeps
        them at least 1.4 cm apart).
    capsule_required
        (P,) what the capsules must keep to prove ``required`` on the meshes: ``required``
        itself, except for a pair whose capsules already come within
        :data:`CAPSULE_SLACK` of it at the rest pose (the Panda's fingers and its link 5,
        the xArm's links 2 and 4, whose capsules overlap where the meshes do not): such a
        pair is kept, on the capsules, no closer than at rest less the slack, and its
        meshes are checked at the poses where it comes nearer.
    rest_capsules
        (P,) the capsule distances at the rest pose.
    reach
        (n,) m per unit of each joint: how fast any point of the robot moves, at most, per
        rad/s (per m/s on a prismatic joint) of that joint, whatever the pose: the
        distance from the joint's origin to the farthest capsule point beyond it, along
        the chain.
    closing
        (P, n) how fast each pair may close, at most, per unit of each joint: ``reach`` on
        the joints that move one body of the pair relative to the other (for a body
        against the floor or an obstacle, every joint before it; for two bodies, the
        joints between them along the tree: those before both move them together), 0 on
        the others.
    """

    robot: Robot
    environment: Environment
    meshes: pin.GeometryModel
    capsules: pin.GeometryModel
    pairs: tuple[tuple[str, str], ...]
    with_environment: np.ndarray
    required: np.ndarray
    capsule_required: np.ndarray
    rest_capsules: np.ndarray
    reach: np.ndarray
    closing: np.ndarray

    @property
    def n_pairs(self) -> int:
        return len(self.pairs)


def build_scene(
    robot: Robot, environment: Environment, rest: np.ndarray | None = None
) -> Scene | None:
    """The scene of ``robot`` in ``environment``, or None when the robot has no
    collision geometry. ``rest``: the (k, n) poses a motion rests at (its first and last;
    default :func:`~excite.model.limits.rest_position`), which set the distances pairs
    are held at (:attr:`Scene.required`)."""
    model, own = robot.model, robot.collision_model
    if own is None:
        return None
    meshes = own.copy()
    capsules = pin.GeometryModel()
    extents = np.zeros(own.ngeoms)
    for k, item in enumerate(own.geometryObjects):
        a, b, radius = _capsule(item.geometry)
        axis = b - a
        length = float(np.linalg.norm(axis))
        z = axis / length if length > 1e-12 else np.array([0.0, 0.0, 1.0])
        turn = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), z).matrix()
        local = item.placement * pin.SE3(turn, 0.5 * (a + b))
        shape = coal.Capsule(radius, length)
        capsules.addGeometryObject(
            pin.GeometryObject(item.name, item.parentJoint, item.parentFrame, local, shape)
        )
        ends = [item.placement.act(a), item.placement.act(b)]
        extents[k] = max(np.linalg.norm(e) for e in ends) + radius
    objects = own.geometryObjects
    pairs = [(body_name(model, objects[p.first]), body_name(model, objects[p.second]))
             for p in own.collisionPairs]  # fmt: skip
    for p in own.collisionPairs:
        capsules.addCollisionPair(pin.CollisionPair(p.first, p.second))
    fixed = []
    if environment.floor is not None:
        floor = coal.Halfspace(np.array([0.0, 0.0, 1.0]), environment.floor)
        fixed.append(("floor", floor, pin.SE3.Identity()))
    fixed += [(o.name, o.shape(), o.placement()) for o in environment.obstacles]
    first = {j for j in range(1, model.njoints) if model.parents[j] == 0}
    env_pairs = 0
    for name, shape, placement in fixed:
        for target in (meshes, capsules):
            index = target.addGeometryObject(pin.GeometryObject(name, 0, 0, placement, shape))
        for k, item in enumerate(own.geometryObjects):
            if name == "floor" and (item.parentJoint == 0 or item.parentJoint in first):
                continue  # the base and the first moving bodies may touch the floor
            for target in (meshes, capsules):
                target.addCollisionPair(pin.CollisionPair(k, index))
            pairs.append((body_name(model, item), name))
            env_pairs += 1
    with_environment = np.r_[np.zeros(len(own.collisionPairs), bool), np.ones(env_pairs, bool)]
    poses = np.atleast_2d(rest_position(robot.limits) if rest is None else rest)
    configurations = robot.configuration(poses)
    rest_meshes, rest_capsules = (
        np.min([_distances_at(model, g, c) for c in configurations], axis=0)
        for g in (meshes, capsules)
    )
    required = np.full(len(pairs), environment.clearance)
    own_pairs = ~with_environment
    required[own_pairs] = np.minimum(required[own_pairs], rest_meshes[own_pairs])
    # a pair held at its rest distance keeps it to HOLD_TOLERANCE (else never provable)
    held = required < environment.clearance
    required[held] -= HOLD_TOLERANCE
    touching = own_pairs & (rest_meshes < CONTACT)
    if touching.any():
        near, far = pairs[int(np.argmax(touching))]
        raise CollisionError(f"{robot.name}: {near} and {far} are in contact at a rest "
                             f"pose ({rest_meshes[touching].min():.4g} m); move it (start=, end=)",
                             pair=(near, far))  # fmt: skip
    # only the robot's own pairs are held: the floor and the obstacles keep the clearance
    capsule_required = np.where(
        own_pairs, np.minimum(required, rest_capsules - CAPSULE_SLACK), required
    )
    reach = _reach(model, own, extents)
    closing = np.zeros((len(pairs), model.nv))
    movers = [_joints_before(model, g.parentJoint) for g in capsules.geometryObjects]
    for k, pair in enumerate(capsules.collisionPairs):
        moving = sorted(movers[pair.first] ^ movers[pair.second])
        closing[k, moving] = reach[moving]
    for array in (with_environment, required, capsule_required, rest_capsules, reach, closing):
        array.setflags(write=False)
    return Scene(robot=robot, environment=environment, meshes=meshes, capsules=capsules,
                 pairs=tuple(pairs), with_environment=with_environment, required=required,
                 capsule_required=capsule_required, rest_capsules=rest_capsules,
                 reach=reach, closing=closing)  # fmt: skip


def _joints_before(model: pin.Model, joint: int) -> set[int]:
    """The DOF indices of ``joint`` and the joints before it (none for the universe)."""
    out = set()
    while joint > 0:
        out.add(model.joints[joint].idx_v)
        joint = model.parents[joint]
    return out


def _distances_at(model: pin.Model, geometry: pin.GeometryModel, q: np.ndarray) -> np.ndarray:
    data, geometry_data = model.createData(), geometry.createData()
    pin.computeDistances(model, data, geometry, geometry_data, q)
    return np.array([r.min_distance for r in geometry_data.distanceResults])


def _reach(model: pin.Model, own: pin.GeometryModel, extents: np.ndarray) -> np.ndarray:
    """See :attr:`Scene.reach`: for each DOF, the longest chain of joint offsets from it
    to a geometry beyond it, plus that geometry's extent."""
    reach = np.zeros(model.nv)
    for k, item in enumerate(own.geometryObjects):
        joint, length = item.parentJoint, extents[k]
        while joint > 0:
            index = model.joints[joint].idx_v
            prismatic = model.joints[joint].shortname().startswith("JointModelP")
            reach[index] = max(reach[index], 1.0 if prismatic else length)
            length += float(np.linalg.norm(model.jointPlacements[joint].translation))
            if prismatic:  # its stroke moves what lies beyond it away from the joints before
                at = model.joints[joint].idx_q
                low, high = model.lowerPositionLimit[at], model.upperPositionLimit[at]
                length += float(max(abs(low), abs(high)))
            joint = model.parents[joint]
    return reach
