"""Meshcat replay and standalone HTML pages of a trajectory (imported on demand).

Both draw the robot's visual model (its URDF meshes or primitives) through
``pinocchio.visualize.MeshcatVisualizer``. This is the only module that imports
meshcat; ``import excite`` does not.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import tempfile
import time
import warnings
from html import escape as html_escape
from pathlib import Path
from typing import Any

import numpy as np

from ._checks import positive
from .errors import ExciteWarning, OptionError, RobotError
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


def _visualizer(robot: Robot, viewer, visual=None):
    _, MeshcatVisualizer = _meshcat()
    visual = robot.visual_model if visual is None else visual
    if visual is None:
        raise RobotError(
            f"{robot.urdf_path}: the robot has no visual model (its meshes could not be "
            "loaded when it was), so it cannot be drawn"
        )
    # no collision model: pinocchio would load every mesh a second time, hidden
    viz = MeshcatVisualizer(robot.model, None, visual)
    viz.initViewer(viewer=_new_viewer() if viewer is None else viewer)
    viz.loadViewerModel(rootNodeName=robot.name)
    frame_camera(viz.viewer, robot)
    return viz


def frame_camera(viewer, robot: Robot, configurations: np.ndarray | None = None) -> None:
    """Point meshcat's camera at the box that every link's origin stays in (over the
    given configurations; the neutral one by default), the base included, and back it
    off so that the whole box is in view: meshcat's orbit target is the node
    ``/Cameras/default`` (z up), its camera sits in the y-up frame under it. The floor
    grid goes under the robot's lowest visual point at rest (its base's foot)."""
    points = _link_origins(robot, configurations)
    low, high = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (low + high)
    radius = max(0.25, 0.5 * float(np.linalg.norm(high - low)))
    transform = np.eye(4)
    transform[:3, 3] = centre
    viewer["/Cameras/default"].set_transform(transform)
    # far enough that the sphere around the box fills meshcat's 75° field of view, seen
    # from the side and a little above (meshcat's y is up under "rotated")
    direction = np.array([0.75, 0.45, 0.5])
    distance = CAMERA_MARGIN * radius / np.sin(np.radians(37.5))
    viewer["/Cameras/default/rotated/<object>"].set_property(
        "position", (distance * direction / np.linalg.norm(direction)).tolist()
    )
    floor = np.eye(4)
    floor[2, 3] = _lowest_point(robot)
    viewer["/Grid"].set_transform(floor)


def _lowest_point(robot: Robot) -> float:
    """The lowest z of the visual geometry's bounding boxes at the neutral configuration
    (0 without a visual model, or for geometry without a box)."""
    import itertools

    import pinocchio as pin

    visual = robot.visual_model
    if visual is None:
        return 0.0
    model = robot.model
    data, geometry_data = model.createData(), visual.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    pin.updateGeometryPlacements(model, data, visual, geometry_data)
    lowest = 0.0
    for geometry, placement in zip(visual.geometryObjects, geometry_data.oMg, strict=True):
        try:
            geometry.geometry.computeLocalAABB()
            box = geometry.geometry.aabb_local
            low, high = np.array(box.min_), np.array(box.max_)
        except Exception:  # a geometry without a bounding box does not move the floor
            continue
        # aabb_local is in the geometry's frame, the mesh scale already applied
        corners = np.array(list(itertools.product(*zip(low, high, strict=True))))
        world = corners @ np.asarray(placement.rotation).T + np.asarray(placement.translation)
        lowest = min(lowest, float(world[:, 2].min()))
    return lowest


#: How much farther than the distance at which the box's sphere just fills the view.
CAMERA_MARGIN = 1.1


def _link_origins(robot: Robot, configurations: np.ndarray | None) -> np.ndarray:
    """Every frame origin of the model (links, joints, tool frames) over the
    configurations, (k, 3), the base's origin included."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    if configurations is None:
        configurations = pin.neutral(model)[None]
    step = max(1, len(configurations) // 200)
    points = [np.zeros(3)]
    for config in configurations[::step]:
        pin.framesForwardKinematics(model, data, config)
        points.extend(np.array(frame.translation) for frame in data.oMf)
    return np.array(points)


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
    robot: Robot,
    traj: Trajectory,
    path: str | os.PathLike[str],
    *,
    fps: float = 30.0,
    max_mb: float = 5.0,
) -> Path:
    """Write a standalone HTML page that plays the trajectory offline in any browser.

    The page is meshcat's ``static_html`` with the robot's meshes and an Animation of
    the trajectory at ``fps`` frames per second (looping), titled with the robot and the
    trajectory, the camera fitted to the box that every link's origin stays in during
    the whole motion (:func:`frame_camera`). A temporary meshcat server is started to
    build it and closed afterwards. A page above ``max_mb`` megabytes is built again
    with its meshes simplified (quadric decimation, ``trimesh`` with
    ``fast_simplification``) to the share of triangles that fits, and drawn in a
    plain colour (a simplified mesh loses its materials), then, if it still does not
    fit, with fewer frames per second (down to ``MIN_FPS``, 10); an ExciteWarning says
    when it still does not fit. Measured: a UR5 design of 110 s was 24.5 MB in 0.1
    (meshes loaded twice), 12.7 MB with them once, 4.4 MB with both levers (30 fps
    asked, 20 given).
    """
    meshcat, _ = _meshcat()
    _check(robot, traj)
    max_mb = positive(max_mb, "max_mb", "a positive size in megabytes")
    path = Path(path)
    times = _frames(traj, fps, 1.0)
    q, _, _ = traj.sample(times)
    configurations = robot.configuration(q)
    html = _page(meshcat, robot, robot.visual_model, traj, configurations, fps)
    share = 1.0
    with tempfile.TemporaryDirectory() as folder:
        visual = robot.visual_model
        for _ in range(SIMPLIFY_ROUNDS):  # decimation does not hit its target exactly
            if len(html) <= max_mb * 1e6:
                break
            meshes = sum(len(blob) for blob in _MESH_DATA.findall(html))
            room = max_mb * 1e6 - (len(html) - meshes)  # what the meshes may take
            if room <= 0 or meshes == 0:
                break
            share *= MESH_MARGIN * room / meshes
            simpler = _simplified(robot, share, Path(folder))
            if simpler is None:
                break
            visual = simpler
            html = _page(meshcat, robot, visual, traj, configurations, fps)
        while len(html) > max_mb * 1e6 and fps > MIN_FPS:  # then fewer frames
            fps = max(MIN_FPS, fps / 1.5)
            configurations = robot.configuration(traj.sample(_frames(traj, fps, 1.0))[0])
            html = _page(meshcat, robot, visual, traj, configurations, fps)
        if len(html) > max_mb * 1e6:
            warnings.warn(
                f"{path}: the replay page is {len(html) / 1e6:.1f} MB, above max_mb = "
                f"{max_mb:g} (fewer frames per second make it smaller)",
                ExciteWarning,
                stacklevel=2,
            )
    try:
        path.write_text(html)
    except OSError as exc:
        raise OptionError(f"{path}: cannot write the page: {exc}", argument="path") from None
    return path


def _page(meshcat, robot: Robot, visual, traj: Trajectory, configurations, fps: float) -> str:
    """The static page: meshes, camera, animation and title."""
    viewer = _new_viewer()
    try:
        viz = _visualizer(robot, viewer, visual)
        frame_camera(viewer, robot, configurations)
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
    title = html_escape(f"{robot.name}: exciting trajectory, {traj.segments} segments, "
                        f"{traj.duration:.1f} s (excite)")  # fmt: skip
    return html.replace("<title>MeshCat</title>", f"<title>{title}</title>", 1)


#: The embedded mesh files of a meshcat page, and the share of the room left for the
#: meshes that their decimated triangles aim at (binary STL is denser than DAE text,
#: and decimation does not hit its target exactly).
_MESH_DATA = re.compile(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)")
MESH_MARGIN = 0.7
SIMPLIFY_ROUNDS = 3
#: A page above max_mb after its meshes are simplified is animated at fewer frames per
#: second, down to this.
MIN_FPS = 10.0


def _simplified(robot: Robot, share: float, folder: Path):
    """A copy of the visual model whose meshes keep ``share`` of their triangles
    (decimated STL files in ``folder``), or None when none can be."""
    try:
        import trimesh
    except ImportError:  # pragma: no cover - trimesh comes with yourdfpy
        return None
    assert robot.visual_model is not None
    visual = robot.visual_model.copy()
    changed = False
    for i, geometry in enumerate(visual.geometryObjects):
        mesh_path = getattr(geometry, "meshPath", "")
        if not mesh_path or not Path(mesh_path).is_file():
            continue
        try:
            mesh: Any = trimesh.load(mesh_path, force="mesh")  # a Trimesh, with force="mesh"
            faces = len(mesh.faces)
            target = max(200, int(faces * share))
            if target >= faces:
                continue
            mesh = mesh.simplify_quadric_decimation(face_count=target)
        except Exception:  # an unreadable or undecimatable mesh stays as it is
            continue
        out = folder / f"{i}_{Path(mesh_path).stem}.stl"
        mesh.export(out)
        geometry.meshPath = str(out)
        changed = True
    return visual if changed else None
