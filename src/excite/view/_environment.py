"""What stands around the robot on a replay: where the floor grid goes, the obstacles
drawn where they stand (and what of them the camera frames), and the instant of least
clearance in the page's title and caption.

The drawing goes through the meshcat module that :mod:`.viz` imports and passes in (only
:mod:`.viz` imports meshcat).
"""

from __future__ import annotations

import itertools
import math
from html import escape as html_escape
from typing import Any

import numpy as np

from ..collision.clearance import Clearance
from ..collision.obstacles import Box, Environment, Sphere
from ..model.robot import Robot
from ..motion.trajectory import Trajectory

__all__ = [
    "ENVIRONMENT_NODE",
    "FLOOR_MARGIN",
    "OBSTACLE_COLOUR",
    "OBSTACLE_OPACITY",
    "clearance_line",
    "draw_environment",
    "floor_grid",
    "least_clearance",
    "obstacle_path",
    "obstacle_points",
    "titled",
]

#: The meshcat node the obstacles hang from (placed like the robot's node, so the
#: robot's base frame is its frame).
ENVIRONMENT_NODE = "environment"
#: The obstacles' colour (0xRRGGBB, an orange unlike the robot's greys and the grid) and
#: opacity (the robot stays visible behind and inside them).
OBSTACLE_COLOUR = 0xFF8C1A
OBSTACLE_OPACITY = 0.4
#: The floor grid's half side over the motion's reach around the base.
FLOOR_MARGIN = 1.25
#: meshcat's cylinder stands along its own y axis, an obstacle's along its z axis: the
#: rotation by +90° about x that takes y to z.
_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])


def obstacle_path(name: str) -> str:
    """The meshcat path of the obstacle named ``name`` (a ``/`` in it would nest nodes,
    so it becomes ``_``)."""
    return f"{ENVIRONMENT_NODE}/{name.replace('/', '_')}"


def obstacle_points(environment: Environment | None, points: np.ndarray) -> np.ndarray:
    """What of the obstacles the camera frames: the corners of each obstacle's bounding
    box in the base frame clamped to the box of ``points``, (k, 3), the robot's over the
    motion (so a wall or a table does not push the robot away to a corner of the view);
    obstacles outside that box are left out. Returns (m, 3)."""
    low, high = points.min(axis=0), points.max(axis=0)
    corners = [np.zeros((0, 3))]
    for obstacle in () if environment is None else environment.obstacles:
        if isinstance(obstacle, Box):
            half = np.array(obstacle.size) / 2
        elif isinstance(obstacle, Sphere):
            half = np.full(3, obstacle.radius)
        else:
            half = np.array([obstacle.radius, obstacle.radius, obstacle.length / 2])
        placement = obstacle.placement()
        local = np.array(list(itertools.product(*zip(-half, half, strict=True))))
        placed = local @ np.asarray(placement.rotation).T + np.asarray(placement.translation)
        if (placed.max(axis=0) >= low).all() and (placed.min(axis=0) <= high).all():
            corners.append(np.clip(placed, low, high))
    return np.concatenate(corners)


def floor_grid(
    environment: Environment | None,
    rest: np.ndarray,
    points: np.ndarray,
    offset: np.ndarray,
    eye: np.ndarray,
) -> np.ndarray:
    """The transform (4, 4) of meshcat's grid (20 by 20 in 40 cells) in the scene.

    Under the base, at the environment's floor; without an environment (or without a
    floor, the grid then hidden), at the lowest of the points ``rest``, (k, 3), the
    robot's geometry at rest, or at the base if that is lower. It spans
    ``FLOOR_MARGIN`` times the motion's reach around the base (``points``, (k, 3), its
    geometry over the motion), and stays in front of the eye (headless Chromium drew the
    lines of meshcat's 20 m grid that pass behind the camera in the wrong place, above
    and behind the robot). ``offset`` (3,) is the robot's world in the scene, ``eye``
    (3,) the camera, looking at the scene's origin.
    """
    if environment is None or environment.floor is None:
        height = min(0.0, float(rest[:, 2].min()))
    else:
        height = float(environment.floor)
    foot = np.array([0.0, 0.0, height])
    distance = float(np.linalg.norm(eye))
    back = eye / distance
    reach = max(0.5, float(np.abs(points[:, :2]).max()))
    room = (0.9 * distance - (offset + foot) @ back) / np.abs(back[:2]).sum()
    half = min(FLOOR_MARGIN * reach, room)
    floor = np.diag([half / 10, half / 10, half / 10, 1.0])
    floor[:3, 3] = offset + foot
    return floor


def draw_environment(
    meshcat: Any, viewer: Any, environment: Environment | None, base: np.ndarray
) -> None:
    """Draw ``environment``'s obstacles under :data:`ENVIRONMENT_NODE` of ``viewer``, each
    at its placement in the base frame, semi-transparent in :data:`OBSTACLE_COLOUR`, and
    show meshcat's grid (placed at the floor by the caller) only if it has a floor.

    Parameters
    ----------
    meshcat
        The meshcat module.
    viewer
        A ``meshcat.Visualizer``; what an earlier replay drew under the node goes first.
    environment
        The floor and obstacles, or None (nothing drawn, the grid left as it is).
    base
        (4, 4), the robot's base frame in the scene (the transform of the robot's node).
    """
    viewer[ENVIRONMENT_NODE].delete()
    if environment is None:
        return
    viewer["/Grid"].set_property("visible", environment.floor is not None)
    viewer[ENVIRONMENT_NODE].set_transform(base)
    geometry = meshcat.geometry
    material = geometry.MeshLambertMaterial(color=OBSTACLE_COLOUR, opacity=OBSTACLE_OPACITY)
    for obstacle in environment.obstacles:
        transform = np.asarray(obstacle.placement().homogeneous)
        if isinstance(obstacle, Box):
            shape = geometry.Box(list(obstacle.size))
        elif isinstance(obstacle, Sphere):
            shape = geometry.Sphere(obstacle.radius)
        else:
            shape = geometry.Cylinder(obstacle.length, obstacle.radius)
            transform = transform @ _Y_TO_Z
        node = viewer[obstacle_path(obstacle.name)]
        node.set_object(shape, material)
        node.set_transform(transform)


def least_clearance(
    robot: Robot, traj: Trajectory, clearance: Clearance | None
) -> Clearance | None:
    """The clearance to show: ``clearance`` when given; else, when the trajectory has an
    environment and the robot collision geometry, the trajectory's against exactly that
    environment (:meth:`~excite.Trajectory.clearance`, seconds); else None."""
    environment = traj.environment
    if clearance is not None or environment is None or robot.collision_model is None:
        return clearance
    # each given explicitly: an empty environment (no floor, no obstacle) stays empty
    return traj.clearance(robot, obstacles=environment.obstacles, floor=environment.floor,
                          clearance=environment.clearance)  # fmt: skip


def clearance_line(clearance: Clearance | None) -> str | None:
    """One line: the least clearance, when and between which two bodies, e.g. ``least
    clearance 0.021 m at t = 12.34 s (forearm_link - floor)``, followed by ``: COLLISION
    (required ... m)`` when it is not ``ok``; None without a clearance or when no pair of
    bodies may meet."""
    if clearance is None or not math.isfinite(clearance.distance):
        return None
    bound = "" if clearance.exact else "about "
    verdict = "" if clearance.ok else f": COLLISION (required {clearance.required:.3g} m)"
    first, second = clearance.pair
    return (f"least clearance {bound}{clearance.distance:.3g} m at t = {clearance.time:.2f} s "
            f"({first} - {second}){verdict}")  # fmt: skip


def titled(html: str, robot: Robot, traj: Trajectory, clearance: Clearance | None) -> str:
    """The meshcat page ``html`` titled with the robot and the trajectory (segments,
    duration) and :func:`clearance_line`; with a clearance, a caption at the bottom left
    says that line too, with a button that pauses the animation at that instant."""
    line = clearance_line(clearance)
    text = f"{robot.name}: exciting trajectory, {traj.segments} segments, {traj.duration:.1f} s"
    title = html_escape(text + ("" if line is None else f"; {line}") + " (excite)")
    html = html.replace("<title>MeshCat</title>", f"<title>{title}</title>", 1)
    if line is None or clearance is None:
        return html
    at = f"{clearance.time:.6f}"  # the animation's clock is the trajectory's
    seek = (f"viewer.animator.pause(); viewer.animator.seek(0); viewer.animator.seek({at}); "
            f"viewer.animator.display_progress({at});")  # fmt: skip
    caption = (
        '<div id="excite-clearance" style="position: fixed; left: 8px; bottom: 8px; '
        "padding: 4px 8px; background: rgba(255, 255, 255, 0.85); border-radius: 4px; "
        f'font: 14px sans-serif; z-index: 10">{html_escape(line)} '
        f'<button type="button" onclick="{seek}">show</button></div>'
    )
    return html.replace("</body>", f"{caption}</body>", 1)
