"""Signed distances of a scene's pairs at given poses, and their gradients.

Distances come from coal through Pinocchio (``computeDistances``): on the hulls they
are signed (negative: the penetration depth) with the witness points p₁, p₂ and the
normal n from the first body to the second. Their gradient in the joint coordinates is

    ∂d/∂q = nᵀ (J(p₂) - J(p₁)),     J(p) = J_v - [p]× J_ω,

J(p) the linear Jacobian of the point p fixed on its body, from the body's joint
Jacobian in the world frame (``getJointJacobian(..., WORLD)``: linear part at the world
origin, angular part); an obstacle's J is zero. The witness points are those of the pose
itself: between convex shapes they move continuously with it while the nearest features
(vertex, edge, face) stay the same, and jump where two features are equally near (the
distance is continuous there and the gradient one of theirs).

Poses are first screened by coal's collision test with each pair's margin as
``security_margin``: :func:`distances` with ``margins`` returns every exact distance of a
pose with some pair within its margin and the margins themselves (lower bounds) for the
other poses; :func:`penalty` computes only the pairs the test flags (``computeDistance``),
the others standing at their targets.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .scene import TOLERANCE, Scene

__all__ = ["distances", "mesh_distances", "penalty"]


def _skew(p: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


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


def penalty(
    scene: Scene, configurations: np.ndarray, targets: np.ndarray, scale: float
) -> tuple[float, np.ndarray, np.ndarray]:
    """C = Σᵢₖ max(0, (targetₖ - dᵢₖ) / scale)² over N configurations and the P pairs,
    its gradient (N, nv) in the joint coordinates, and lower bounds of the distances
    (N, P): exact where a pair is within its target, the targets elsewhere."""
    model, geometry = scene.robot.model, scene.hulls
    data, geometry_data = model.createData(), _data(geometry, targets)
    objects = geometry.geometryObjects
    joints = [(objects[p.first].parentJoint, objects[p.second].parentJoint)
              for p in geometry.collisionPairs]  # fmt: skip
    values = np.empty((len(configurations), scene.n_pairs))
    gradient = np.zeros((len(configurations), model.nv))
    total = 0.0
    for i, q in enumerate(configurations):
        values[i] = targets
        if not pin.computeCollisions(model, data, geometry, geometry_data, q, False):
            continue
        near = [k for k, r in enumerate(geometry_data.collisionResults) if r.isCollision()]
        results = {k: pin.computeDistance(geometry, geometry_data, k) for k in near}
        for k, result in results.items():
            values[i, k] = result.min_distance
        short = (targets - values[i]) / scale
        active = np.flatnonzero(short > 0)
        if not len(active):
            continue
        total += float(np.sum(short[active] ** 2))
        pin.computeJointJacobians(model, data, q)
        for index in active:
            k = int(index)
            result = results[k]
            normal = np.asarray(result.normal)
            grad = np.zeros(model.nv)
            for joint, point, sign in ((joints[k][0], result.getNearestPoint1(), -1.0),
                                       (joints[k][1], result.getNearestPoint2(), 1.0)):  # fmt: skip
                if joint == 0:
                    continue
                jacobian = pin.getJointJacobian(model, data, joint, pin.WORLD)
                linear = jacobian[:3] - _skew(np.asarray(point)) @ jacobian[3:]
                grad += sign * (normal @ linear)
            gradient[i] -= 2.0 * short[k] / scale * grad
    return total, gradient, values
