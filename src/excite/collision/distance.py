"""Signed distances of a scene's pairs at given poses, and their gradients.

Distances come from coal through Pinocchio (``computeDistances``): on the hulls they
are signed (negative: the penetration depth) with the witness points p₁, p₂ and the
normal n from the first body to the second. Their gradient in the joint coordinates is

    ∂d/∂q = nᵀ (J(p₂) - J(p₁)),     J(p) = J_v - [p]× J_ω,   nᵀ J(p) = [n, -(n × p)] J,

J(p) the linear Jacobian of the point p fixed on its body, from the body's joint
Jacobian in the world frame (``getJointJacobian(..., WORLD)``: linear part at the world
origin, angular part); an obstacle's J is zero. The witness points are those of the pose
itself: between convex shapes they move continuously with it while the nearest features
(vertex, edge, face) stay the same, and jump where two features are equally near (the
distance is continuous there and the gradient one of theirs).

Poses are first screened by coal's collision test with each pair's margin as
``security_margin``: :func:`distances` with ``margins`` returns every exact distance of a
pose with some pair within its margin and the margins themselves (lower bounds) for the
other poses.

:func:`penalty` computes only the pairs that a :class:`DistanceCache` cannot prove beyond
their targets (``computeDistance``), the others standing at their targets. Along the
straight motion from a pose c to a pose q in joint coordinates pair k closes by at most
Σ_j closing_kj |q_j - c_j| (:attr:`~excite.collision.scene.Scene.closing`, the bound
of :mod:`excite.collision.clearance`), so

    d_k(q) ≥ d_k(c) - Σ_j closing_kj |q_j - c_j|:

the poses an optimisation penalises move a little per iteration, and a pair once found
far from its target is not computed again until its pose has moved enough to close the
gap. The bound only skips work: the penalty and its gradient are those of every pair
computed exactly, to GJK's tolerance (:data:`~excite.collision.scene.TOLERANCE`): coal's
solver carries its state from one call to the next, and one pair computed twice at one
pose was measured to differ by up to 1.6e-9 m (UR5, 200 poses).
"""

from __future__ import annotations

import itertools
import operator
import threading

import numpy as np
import pinocchio as pin

from .scene import TOLERANCE, Scene

__all__ = ["DistanceCache", "distances", "mesh_distances", "penalty"]


def _data(geometry: pin.GeometryModel, margins: np.ndarray | None = None) -> pin.GeometryData:
    """Geometry data with tight distance tolerances and, with ``margins``, each pair's
    margin as coal's ``security_margin`` (see the module's docstring)."""
    data = geometry.createData()
    for request in data.distanceRequests:
        request.gjk_tolerance = request.epa_tolerance = TOLERANCE
    if margins is not None:
        for k, margin in enumerate(margins):
            data.collisionRequests[k].security_margin = float(margin)
    return data


def distances(
    scene: Scene, configurations: np.ndarray, margins: np.ndarray | None = None
) -> np.ndarray:
    """(N, P) signed hull distances at N Pinocchio configurations (N, nq); with
    ``margins`` (P,), a pose whose pairs are all farther apart than their margins gets
    the margins instead (lower bounds, see the module's docstring)."""
    model, geometry = scene.robot.model, scene.hulls
    data = model.createData()
    geometry_data = _data(geometry, margins)
    out = np.empty((len(configurations), scene.n_pairs))
    for i, q in enumerate(configurations):
        if margins is not None and not pin.computeCollisions(
            model, data, geometry, geometry_data, q, False
        ):
            out[i] = margins
            continue
        pin.computeDistances(model, data, geometry, geometry_data, q)
        out[i] = [r.min_distance for r in geometry_data.distanceResults]
    return out


def mesh_distances(scene: Scene, configurations: np.ndarray, which: np.ndarray) -> np.ndarray:
    """(N, P) distances on the meshes where ``which`` (N, P) is True, +inf elsewhere (a
    mesh pair in contact gives 0 or a small negative number: coal's mesh distances are
    not signed)."""
    model, geometry = scene.robot.model, scene.meshes
    data, geometry_data = model.createData(), geometry.createData()
    out = np.full(which.shape, np.inf)
    for i in np.flatnonzero(which.any(axis=1)):
        pin.updateGeometryPlacements(model, data, geometry, geometry_data, configurations[i])
        for k in np.flatnonzero(which[i]):
            out[i, k] = pin.computeDistance(geometry, geometry_data, int(k)).min_distance
    return out


class DistanceCache:
    """The hull distances a scene's pairs had where they were last computed, which bound
    them at new poses (see the module's docstring).

    For each number of poses N (a penalty's poses: the chords of the first optimisation,
    the quintics of a repair round), slot i keeps, for each pair, the last pose i where
    that pair's distance was computed and the distance; the poses of one penalty (its
    i-th pose, evaluation after evaluation) share slot i. Its content decides which pairs
    are computed, not the penalty: a pair is skipped only when proven beyond its target
    (each slot holds a true distance at a true pose, whichever optimisation put it
    there). Mutable, unlike the results, and safe to share between threads (a lock keeps
    each pose and its distance together); a copy sent to another process starts empty.
    """

    def __init__(self) -> None:
        self._slots: dict[tuple[int, ...], tuple[np.ndarray, np.ndarray]] = {}
        self._lock = threading.Lock()

    def __getstate__(self) -> dict[str, object]:
        return {}

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__init__()  # type: ignore[misc]

    def needed(
        self, closing: np.ndarray, coordinates: np.ndarray, targets: np.ndarray
    ) -> np.ndarray:
        """(N, P) True where pair k at pose i of ``coordinates`` (N, n) may be within its
        target: not proven beyond it by the distance kept (``closing`` (P, n)); True
        wherever the bound is not a number."""
        shape = (len(coordinates), len(targets), coordinates.shape[1])
        with self._lock:  # read in place, under the lock (a copy cost 4x the bound)
            if shape not in self._slots:
                self._slots[shape] = np.zeros(shape), np.full(shape[:2], -np.inf)
            poses, distances = self._slots[shape]
            moved = coordinates[:, None, :] - poses
            np.abs(moved, out=moved)
            bound = distances - np.einsum("ikj,kj->ik", moved, closing)
        return ~(bound > targets)

    def keep(self, coordinates: np.ndarray, values: np.ndarray, computed: np.ndarray) -> None:
        """Keep the ``values`` (N, P) computed (where ``computed``) at ``coordinates``."""
        i, k = np.nonzero(computed)
        with self._lock:
            poses, distances = self._slots[(*computed.shape, coordinates.shape[1])]
            poses[i, k] = coordinates[i]
            distances[i, k] = values[i, k]


def penalty(
    scene: Scene,
    coordinates: np.ndarray,
    targets: np.ndarray,
    scale: float,
    cache: DistanceCache | None = None,
) -> tuple[float, np.ndarray, np.ndarray]:
    """C = Σᵢₖ max(0, (targetₖ - dᵢₖ) / scale)² over N poses (N, n joint coordinates)
    and the P pairs, its gradient (N, n), and lower bounds of the distances (N, P): exact
    where computed, the targets elsewhere. Pairs ``cache`` proves beyond their targets
    are not computed (a fresh cache without one: every pair is), and the others are kept
    in it."""
    model, geometry = scene.robot.model, scene.hulls
    data, geometry_data = model.createData(), _data(geometry)
    cache = DistanceCache() if cache is None else cache
    configurations = scene.robot.configuration(coordinates)  # checks the coordinates
    coordinates = np.asarray(coordinates, dtype=float)
    needed = cache.needed(scene.closing, coordinates, targets)
    objects = geometry.geometryObjects
    joints = [(objects[p.first].parentJoint, objects[p.second].parentJoint)
              for p in geometry.collisionPairs]  # fmt: skip
    values = np.tile(np.asarray(targets, dtype=float), (len(coordinates), 1))
    wanted = [float(t) for t in targets]
    zero = np.zeros((6, model.nv))  # an obstacle's (the universe's) Jacobian
    # per pair short of its target: pose, shortfall, normal, witness points, Jacobians
    pose, shorts, normals, points, jacobians = [], [], [], [], []
    rows, pairs = np.nonzero(needed)
    for i, group in itertools.groupby(zip(rows.tolist(), pairs.tolist(), strict=True),
                                      key=operator.itemgetter(0)):  # fmt: skip
        q = configurations[i]
        pin.updateGeometryPlacements(model, data, geometry, geometry_data, q)
        computed = False
        for _, k in group:
            result = pin.computeDistance(geometry, geometry_data, k)
            values[i, k] = result.min_distance
            short = (wanted[k] - result.min_distance) / scale
            if short <= 0:
                continue
            if not computed:
                pin.computeJointJacobians(model, data, q)
                computed = True
            pose.append(i)
            shorts.append(short)
            normals.append(np.array(result.normal))
            points.append((np.array(result.getNearestPoint1()),
                           np.array(result.getNearestPoint2())))  # fmt: skip
            jacobians.append([zero if joint == 0 else pin.getJointJacobian(model, data, joint,
                              pin.WORLD) for joint in joints[k]])  # fmt: skip
    gradient = np.zeros((len(coordinates), model.nv))
    if not pose:
        cache.keep(coordinates, values, needed)
        return 0.0, gradient, values
    short_array = np.array(shorts)
    normal = np.array(normals)
    witness = np.array(points)  # (A, 2, 3)
    jacobian = np.array(jacobians)  # (A, 2, 6, nv)
    # nᵀ J(p) = [n, -(n × p)] J (the module's docstring), for both witness points
    rows_6 = np.concatenate([np.broadcast_to(normal[:, None], witness.shape),
                             -np.cross(normal[:, None], witness)], axis=2)  # fmt: skip
    along = np.einsum("asc,ascv->asv", rows_6, jacobian)
    np.add.at(gradient, np.array(pose), (-2.0 / scale * short_array)[:, None]
              * (along[:, 1] - along[:, 0]))  # fmt: skip
    total = float(short_array @ short_array)
    cache.keep(coordinates, values, needed)
    return total, gradient, values
