"""Meshcat replay and standalone HTML pages of a trajectory (imported on demand).

Both draw the robot's visual model (its URDF meshes or primitives) through
``pinocchio.visualize.MeshcatVisualizer``. This is the only module that imports
meshcat; ``import excite`` does not.
"""

from __future__ import annotations

import contextlib
import io
import os
import time
from pathlib import Path

import numpy as np

from ._checks import positive
from .errors import OptionError, RobotError
from .robot import Robot
from .trajectory import Trajectory

__all__ = ["close_viewer", "export_html", "frame_camera", "replay"]


def _meshcat():
    try:
        import meshcat
        import meshcat.animation
        from pinocchio.visualize import MeshcatVisualizer
    except ImportError as exc:  # pragma: no cover - meshcat is a dependency
        raise OptionError(f"the replay needs meshcat: pip install meshcat ({exc})") from None
    return meshcat, MeshcatVisualizer


def _new_viewer():
    """A meshcat.Visualizer with its own server, without meshcat's banner on stdout."""
    meshcat, _ = _meshcat()
    with contextlib.redirect_stdout(io.StringIO()):
        return meshcat.Visualizer()


def close_viewer(viewer) -> None:
    """Stop the server a ``meshcat.Visualizer`` started (meshcat 0.3's own ``close``
    fails) and close its socket."""
    window = getattr(viewer, "window", None)
    process = getattr(window, "server_proc", None)
    if process is not None:
        process.kill()
        process.wait()
    socket = getattr(window, "zmq_socket", None)
    if socket is not None:
        socket.close(linger=0)


def _visualizer(robot: Robot, viewer):
    _, MeshcatVisualizer = _meshcat()
    if robot.visual_model is None:
        raise RobotError(
            f"{robot.urdf_path}: the robot has no visual model (its meshes could not be "
            "loaded when it was), so it cannot be drawn"
        )
    viz = MeshcatVisualizer(robot.model, robot.visual_model, robot.visual_model)
    viz.initViewer(viewer=_new_viewer() if viewer is None else viewer)
    viz.loadViewerModel(rootNodeName=robot.name)
    frame_camera(viz.viewer, robot)
    return viz


def frame_camera(viewer, robot: Robot) -> None:
    """Bring meshcat's default camera, at (3, 1, 0) in its y-up frame and looking at the
    origin, to the arm's scale, a little above and to the side."""
    reach = _reach(robot)
    viewer["/Cameras/default/rotated/<object>"].set_property(
        "position", [1.4 * reach, 0.8 * reach, 1.0 * reach]
    )


def _reach(robot: Robot) -> float:
    """A length scale of the arm: the sum of its joint offsets (at least 0.5 m)."""
    offsets = [np.linalg.norm(placement.translation) for placement in robot.model.jointPlacements]
    return max(0.5, float(np.sum(offsets)))


def _frames(traj: Trajectory, fps: float, speed: float) -> np.ndarray:
    fps = positive(fps, "fps", "a positive number of frames per second")
    speed = positive(speed, "speed", "a positive factor")
    times = np.arange(0.0, traj.duration, speed / fps)
    return np.append(times, traj.duration)


def _check(robot: Robot, traj: Trajectory) -> None:
    if traj.joint_names != robot.joint_names:
        raise OptionError(
            f"traj: made for joints {list(traj.joint_names)}, the robot has "
            f"{list(robot.joint_names)}"
        )


def replay(
    robot: Robot,
    traj: Trajectory,
    *,
    speed: float = 1.0,
    open: bool = False,
    fps: float = 30.0,
    viewer=None,
):
    """Play the trajectory live in meshcat, in real time divided by ``speed``.

    Starts a meshcat server (or uses ``viewer``, a ``meshcat.Visualizer``), prints its
    URL, opens a browser when ``open``, and returns the pinocchio ``MeshcatVisualizer``
    (``excite.viz.close_viewer(viz.viewer)`` stops a server it started).
    """
    _check(robot, traj)
    times = _frames(traj, fps, speed)
    viz = _visualizer(robot, viewer)
    print(f"meshcat: {viz.viewer.url()}")
    if open:
        viz.viewer.open()
    q, _, _ = traj.sample(times)
    configurations = robot.configuration(q)
    start = time.perf_counter()
    for t, config in zip(times, configurations, strict=True):
        delay = t / speed - (time.perf_counter() - start)
        if delay > 0:
            time.sleep(delay)
        viz.display(config)
    return viz


def export_html(
    robot: Robot, traj: Trajectory, path: str | os.PathLike[str], *, fps: float = 30.0
) -> Path:
    """Write a standalone HTML page that plays the trajectory offline in any browser.

    The page is meshcat's ``static_html`` with the robot's meshes and an Animation of
    the trajectory at ``fps`` frames per second (looping). A temporary meshcat server
    is started to build it and closed afterwards.
    """
    meshcat, _ = _meshcat()
    _check(robot, traj)
    times = _frames(traj, fps, 1.0)
    q, _, _ = traj.sample(times)
    configurations = robot.configuration(q)
    viewer = _new_viewer()
    try:
        viz = _visualizer(robot, viewer)
        viz.display(configurations[0])
        animation = meshcat.animation.Animation(default_framerate=fps)
        for frame_index, config in enumerate(configurations):
            with animation.at_frame(viewer, frame_index) as frame:
                viz.viewer = frame  # record the placements into the frame
                try:
                    viz.display(config)
                finally:
                    viz.viewer = viewer
        viewer.set_animation(animation, play=True, repetitions=1_000_000)
        html = viewer.static_html()
    finally:
        close_viewer(viewer)
    path = Path(path)
    path.write_text(html)
    return path
