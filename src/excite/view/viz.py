"""Meshcat replay and standalone HTML pages of a trajectory (imported on demand).

Both draw the robot's visual model (its URDF meshes or primitives) through
``pinocchio.visualize.MeshcatVisualizer``. This is the only module that imports
meshcat; ``import excite`` does not.
"""

from __future__ import annotations

import base64
import contextlib
import io
import os
import re
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .._checks import positive
from ..collision.clearance import Clearance
from ..collision.obstacles import Environment
from ..errors import ExciteWarning, OptionError, RobotError
from ..model.robot import Robot
from ..motion.trajectory import Trajectory
from . import _environment as env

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


def _visualizer(robot: Robot, viewer, visual=None, configurations=None, flat: bool = False,
                environment: Environment | None = None):  # fmt: skip
    """Pinocchio's MeshcatVisualizer of ``visual`` (the robot's by default) under the node
    ``robot.name``, the camera framed on ``configurations`` with ``environment``
    (:func:`frame_camera`); ``flat`` (for tests): each link in its own unlit colour
    (:func:`_flat_colours`), no axes, a black background."""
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
    if flat:  # the ambient light alone, at full intensity: Phong shading gives the colour
        import pinocchio as pin

        colours = _flat_colours(robot)
        for geometry in visual.geometryObjects:  # drawn again, in its colour
            colour = [*colours[geometry.name], 1.0]
            viz.loadViewerGeometryObject(geometry, pin.GeometryType.VISUAL, colour)
        for light in ("PointLightNegativeX", "PointLightPositiveX", "FillLight", "SpotLight"):
            viz.viewer[f"/Lights/{light}"].set_property("visible", False)
        viz.viewer["/Lights/AmbientLight/<object>"].set_property("intensity", 1.0)
        viz.viewer["/Axes"].set_property("visible", False)
        viz.setBackgroundColor(col_top=[0.0, 0.0, 0.0], col_bot=[0.0, 0.0, 0.0])
    frame_camera(viz.viewer, robot, configurations, environment)
    return viz


def _flat_colours(robot: Robot) -> dict[str, tuple[float, float, float]]:
    """An RGB colour for each visual geometry, one per link (its parent frame), the hues
    evenly spread."""
    import colorsys

    assert robot.visual_model is not None
    geometries = robot.visual_model.geometryObjects
    links = list(dict.fromkeys(geometry.parentFrame for geometry in geometries))
    hues = {link: colorsys.hsv_to_rgb(i / len(links), 1.0, 1.0) for i, link in enumerate(links)}
    return {geometry.name: hues[geometry.parentFrame] for geometry in geometries}


class _View(NamedTuple):
    """Where :func:`frame_camera` puts things in meshcat's scene (z up): ``offset`` (3,),
    the robot's world in the scene, the motion's centre at the scene's origin (meshcat's
    orbit target); ``eye`` (3,), the camera, looking at the origin, z up; ``floor``
    (4, 4), the transform of meshcat's grid (20 by 20 in 40 cells)."""

    offset: np.ndarray
    eye: np.ndarray
    floor: np.ndarray


#: meshcat's camera: a perspective camera with a vertical field of view of 75°, looking
#: at its orbit target, the scene's origin (three.js OrbitControls; moving the node
#: /Cameras/default moves the eye, never the target).
CAMERA_FOV = 75.0
#: The narrowest window (width / height) the framing leaves room for; a narrower one
#: crops the sides.
CAMERA_ASPECT = 4.0 / 3.0
#: Where the camera looks from, in the robot's world (z up): the side and a little above.
CAMERA_DIRECTION = (0.75, -0.5, 0.45)
#: How much wider than the swept geometry's picture the view is (1: it touches the border).
CAMERA_MARGIN = 1.1


def _camera_axes() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The camera's right, up and backward unit vectors in the scene (the backward one
    points from the target to the eye)."""
    back = np.asarray(CAMERA_DIRECTION, dtype=float)
    back /= np.linalg.norm(back)
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    return right, np.cross(back, right), back


def _view(robot: Robot, configurations: np.ndarray | None,
          environment: Environment | None = None) -> _View:  # fmt: skip
    """The framing of :func:`frame_camera`: the nearest eye (on ``CAMERA_DIRECTION``)
    whose picture holds every geometry's bounding box over the configurations, the
    target centring that picture. With ``t_x, t_y`` the half fields of view's tangents
    over ``CAMERA_MARGIN``, a point at ``(x, y)`` across the view and ``s`` along it
    stays in when ``|x - c_x| <= t_x (d - s)`` (same for y): the least ``d`` is
    ``(max(s + x / t_x) + max(s - x / t_x)) / 2``, at ``c_x = t_x (max(s + x / t_x) -
    max(s - x / t_x)) / 2``. The obstacles and the floor: :mod:`._environment`."""
    points = _geometry_points(robot, configurations)
    points = np.concatenate([points, env.obstacle_points(environment, points)])
    right, up, back = _camera_axes()
    reference = 0.5 * (points.min(axis=0) + points.max(axis=0))
    relative = points - reference
    depth = relative @ back
    tan_y = np.tan(np.radians(CAMERA_FOV / 2)) / CAMERA_MARGIN
    target, distance = reference.copy(), float(depth.max()) + 0.1  # in front of the eye
    for axis, tan in ((right, tan_y * CAMERA_ASPECT), (up, tan_y)):
        across = relative @ axis
        plus, minus = float((depth + across / tan).max()), float((depth - across / tan).max())
        target += axis * tan * (plus - minus) / 2
        distance = max(distance, (plus + minus) / 2)
    offset, eye = -target, distance * back
    floor = env.floor_grid(environment, _geometry_points(robot, None), points, offset, eye)
    return _View(offset=offset, eye=eye, floor=floor)


def frame_camera(viewer, robot: Robot, configurations: np.ndarray | None = None,
                 environment: Environment | None = None) -> None:  # fmt: skip
    """Frame the robot's motion in meshcat: the bounding boxes of every visual geometry
    over the given configurations (the neutral one by default) fill the view, seen from
    ``CAMERA_DIRECTION``, in a window at least ``CAMERA_ASPECT`` wide, with the parts of
    ``environment``'s obstacles within their overall box.

    meshcat's camera always looks at the scene's origin, so the robot's node (named
    after the robot) is moved to put the motion's centre there, and meshcat's axes with
    it and ``environment``'s obstacles; the rest of the viewer's scene stays where it is.
    The floor grid goes under the base, at ``environment``'s floor (none without one) or
    the lowest point of the robot's geometry at rest, over the motion's footprint.
    """
    view = _view(robot, configurations, environment)
    shift = np.eye(4)
    shift[:3, 3] = view.offset
    viewer[robot.name].set_transform(shift)  # the robot's node only, not the user's scene
    viewer["/Axes"].set_transform(shift)
    viewer["/Grid"].set_transform(view.floor)
    env.draw_environment(_meshcat()[0], viewer, environment, shift)
    viewer["/Cameras/default"].set_transform(np.eye(4))
    x, y, z = view.eye  # meshcat's camera sits in a y-up frame under /Cameras/default
    viewer["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])


def _geometry_points(robot: Robot, configurations: np.ndarray | None) -> np.ndarray:
    """The corners of every visual geometry's bounding box and every frame's origin,
    placed by Pinocchio at each configuration (the neutral one by default), (k, 3)."""
    import pinocchio as pin

    model, visual = robot.model, robot.visual_model
    data = model.createData()
    if configurations is None:
        configurations = pin.neutral(model)[None]
    boxes = _local_boxes(robot)
    geometry_data = None if visual is None else visual.createData()
    points = [np.zeros((1, 3))]
    for config in configurations:
        pin.framesForwardKinematics(model, data, config)
        points.append(np.array([frame.translation for frame in data.oMf]))
        if geometry_data is not None and boxes:
            pin.updateGeometryPlacements(model, data, visual, geometry_data)
            for index, corners in boxes:
                placement = geometry_data.oMg[index]
                points.append(corners @ placement.rotation.T + placement.translation)
    return np.concatenate(points)


def _local_boxes(robot: Robot) -> list[tuple[int, np.ndarray]]:
    """The 8 corners of each visual geometry's bounding box in its own frame (the mesh
    scale applied), by geometry index; geometry without a box is left out."""
    import itertools

    if robot.visual_model is None:
        return []
    boxes = []
    for index, geometry in enumerate(robot.visual_model.geometryObjects):
        try:
            geometry.geometry.computeLocalAABB()
            box = geometry.geometry.aabb_local
            low, high = np.array(box.min_), np.array(box.max_)
        except Exception:  # a geometry without a bounding box does not frame the view
            continue
        boxes.append((index, np.array(list(itertools.product(*zip(low, high, strict=True))))))
    return boxes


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
    clearance: Clearance | None = None,
):
    """Play the trajectory live in meshcat, in real time divided by ``speed``.

    Starts a meshcat server (or uses ``viewer``, a ``meshcat.Visualizer``), prints its
    URL, opens a browser when ``open``, and returns the pinocchio ``MeshcatVisualizer``
    (``excite.view.viz.close_viewer(viz.viewer)`` stops a server it started). Its visual
    model is the robot's with the DAE meshes sent as STL files (see :func:`export_html`),
    in a folder removed once they are loaded; surroundings and clearance as in the page.
    """
    _check(robot, traj)
    line = env.clearance_line(env.least_clearance(robot, traj, clearance))
    times = _frames(traj, fps, speed)
    q, _, _ = traj.sample(times)
    configurations = robot.configuration(q)
    with tempfile.TemporaryDirectory() as folder:  # the meshes are sent as they load
        visual = _with_meshes(robot, _meshes(robot, only_dae=True), Path(folder))
        viz = _visualizer(robot, viewer, visual, configurations, environment=traj.environment)
    print(f"meshcat: {viz.viewer.url()}" + ("" if line is None else f"\n{line}"))
    if open:
        viz.viewer.open()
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
    clearance: Clearance | None = None,
) -> Path:
    """Write a standalone HTML page that plays the trajectory offline in any browser.

    The page is meshcat's ``static_html`` with the robot's meshes and an Animation of
    the trajectory at ``fps`` frames per second (looping), titled with the robot and the
    trajectory, the camera framed on the whole motion (:func:`frame_camera`). A
    temporary meshcat server is started to build it and closed afterwards. With the
    trajectory's ``environment``, the grid is its floor, its obstacles are drawn, and the
    least clearance (``clearance``, else :meth:`~excite.Trajectory.clearance` if the
    robot has collision geometry: seconds) is in the title and a caption.

    DAE meshes go in as binary STL files (read by ``trimesh``, drawn in the URDF's plain
    colour): meshcat 0.3 draws only some parts of a DAE mesh whose parts have different
    materials (the UR5's joint housings were missing). A page above ``max_mb`` megabytes
    is built again with its meshes simplified (quadric decimation by ``trimesh`` with
    ``fast_simplification``, cautious, of the meshes with their vertices merged; a mesh
    that would lose more than ``SIMPLIFY_AREA_RTOL`` of its area stays as it is) to the
    share of triangles that fits, then, if it still does not fit, with fewer frames per
    second (down to ``MIN_FPS``, 10); an ExciteWarning says when it still does not fit.
    Measured: a UR5 design of 114 s is 10.3 MB with its meshes whole, 4.7 MB with both
    levers (30 fps asked, 20 given).
    """
    return _export(robot, traj, path, fps=fps, max_mb=max_mb, clearance=clearance)


def _export(
    robot: Robot,
    traj: Trajectory,
    path: str | os.PathLike[str],
    *,
    fps: float,
    max_mb: float,
    flat: bool = False,
    clearance: Clearance | None = None,
) -> Path:
    """:func:`export_html`; ``flat``: each link in its own flat colour (for tests)."""
    meshcat, _ = _meshcat()
    _check(robot, traj)
    fps = positive(fps, "fps", "a positive number of frames per second")
    max_mb = positive(max_mb, "max_mb", "a positive size in megabytes")
    clearance = env.least_clearance(robot, traj, clearance)
    path = Path(path)
    configurations = robot.configuration(traj.sample(_frames(traj, fps, 1.0))[0])
    with tempfile.TemporaryDirectory() as folder:
        meshes = _meshes(robot)
        dae = {i: mesh for i, mesh in meshes.items() if _is_dae(robot, i)}
        visual = _with_meshes(robot, dae, Path(folder, "whole"))
        html = _page(meshcat, robot, visual, traj, configurations, fps, flat)
        size = float(len(html))
        if size > max_mb * 1e6:
            room = MESH_MARGIN * (max_mb * 1e6 - (size - _mesh_bytes(html)))
            simpler = _decimated(meshes, room)
            if simpler:
                whole, visual = visual, _with_meshes(robot, dae | simpler, Path(folder, "simpler"))
                for before, after in zip(
                    whole.geometryObjects, visual.geometryObjects, strict=True
                ):
                    if before.meshPath != after.meshPath:  # the page holds the files in base64
                        size -= 4 / 3 * (_bytes(before.meshPath) - _bytes(after.meshPath))
                if size <= max_mb * 1e6 or fps <= MIN_FPS:  # else fewer frames first
                    html = _page(meshcat, robot, visual, traj, configurations, fps, flat)
                    size = len(html)
        while size > max_mb * 1e6 and fps > MIN_FPS:  # then fewer frames
            fps = max(MIN_FPS, fps / 1.5)
            configurations = robot.configuration(traj.sample(_frames(traj, fps, 1.0))[0])
            html = _page(meshcat, robot, visual, traj, configurations, fps, flat)
            size = len(html)
    html = env.titled(html, robot, traj, clearance)
    if len(html) > max_mb * 1e6:
        warnings.warn(
            f"{path}: the replay page is {len(html) / 1e6:.1f} MB, above max_mb = "
            f"{max_mb:g} (fewer frames per second make it smaller)",
            ExciteWarning,
            stacklevel=3,
        )
    try:
        path.write_text(html)
    except OSError as exc:
        raise OptionError(f"{path}: cannot write the page: {exc}", argument="path") from None
    return path


def _page(
    meshcat, robot: Robot, visual, traj: Trajectory, configurations, fps: float, flat: bool
) -> str:
    """The static page: meshes, surroundings, camera and animation (no title)."""
    viewer = _new_viewer()
    try:
        viz = _visualizer(robot, viewer, visual, configurations, flat, traj.environment)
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
        return viewer.static_html()
    finally:
        close_viewer(viewer)


#: The embedded commands of a meshcat page (base64 msgpack), the share of the room left
#: for the meshes that their decimated triangles aim at, and what a triangle of a
#: binary STL file takes in the page (50 bytes, in base64).
_BLOB = re.compile(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)")
MESH_MARGIN = 0.9
STL_FACE_BYTES = 50 * 4 / 3
#: The decimation: fast_simplification's aggression (0 careful, 10 fast: at 7, its
#: default, the UR5's meshes strayed up to 3.5 cm and wrist 3 kept 7 % of its area; at
#: 2, within 1.3 mm and 99 %), the fewest triangles a mesh is cut to, and the change of
#: area beyond which a decimated mesh is not used.
SIMPLIFY_AGGRESSION = 2
MIN_FACES = 200
SIMPLIFY_AREA_RTOL = 0.05
#: A page above max_mb after its meshes are simplified is animated at fewer frames per
#: second, down to this.
MIN_FPS = 10.0


def _mesh_bytes(html: str) -> int:
    """The characters of the page's embedded meshes (its set_object commands)."""
    return sum(
        len(blob)
        for blob in _BLOB.findall(html)
        if b"set_object" in base64.b64decode(blob[:64])  # the command's type comes first
    )


def _bytes(path: str) -> int:
    return Path(path).stat().st_size if Path(path).is_file() else 0


def _is_dae(robot: Robot, index: int) -> bool:
    assert robot.visual_model is not None
    return Path(robot.visual_model.geometryObjects[index].meshPath).suffix.lower() == ".dae"


def _meshes(robot: Robot, only_dae: bool = False) -> dict[int, Any]:
    """The visual model's mesh files read by ``trimesh`` (the DAE ones alone if
    ``only_dae``), their vertices merged, by geometry index; files it cannot read are
    left out. A DAE file repeats a vertex for each of its normals: decimating such a
    mesh moves the vertices along those seams at no cost and wipes out whole surfaces
    (the UR5's forearm lost its tube)."""
    try:
        import trimesh
    except ImportError:  # pragma: no cover - trimesh comes with yourdfpy
        return {}
    meshes: dict[int, Any] = {}
    visual = robot.visual_model
    for i, geometry in enumerate([] if visual is None else visual.geometryObjects):
        mesh_path = getattr(geometry, "meshPath", "")
        if not mesh_path or not Path(mesh_path).is_file() or (only_dae and not _is_dae(robot, i)):
            continue
        try:
            mesh: Any = trimesh.load(mesh_path, force="mesh")  # a Trimesh, with force="mesh"
        except Exception:  # an unreadable mesh stays as it is
            continue
        if len(mesh.faces) and mesh.area > 0:
            mesh.merge_vertices(merge_tex=True, merge_norm=True)
            meshes[i] = mesh
    return meshes


def _with_meshes(robot: Robot, meshes: dict[int, Any], folder: Path):
    """A copy of the visual model whose geometry ``i`` is drawn from ``meshes[i]``,
    written in ``folder`` as a binary STL file (None without a visual model)."""
    if robot.visual_model is None:
        return None
    visual = robot.visual_model.copy()
    folder.mkdir(exist_ok=True)
    for i, mesh in meshes.items():
        geometry = visual.geometryObjects[i]
        out = folder / f"{i}_{Path(geometry.meshPath).stem}.stl"
        mesh.export(out)
        geometry.meshPath = str(out)
    return visual


def _decimated(meshes: dict[int, Any], room: float) -> dict[int, Any]:
    """The meshes decimated, all to the same share of their triangles, to take about
    ``room`` characters of the page as binary STL; those that cannot be, or would lose
    more than ``SIMPLIFY_AREA_RTOL`` of their area, are left out."""
    faces = sum(len(mesh.faces) for mesh in meshes.values())
    share = max(room, 0.0) / (STL_FACE_BYTES * max(faces, 1))
    out = {}
    for i, mesh in meshes.items():
        target = max(MIN_FACES, int(len(mesh.faces) * share))
        if target >= len(mesh.faces):
            continue
        try:
            simple = mesh.simplify_quadric_decimation(
                face_count=target, aggression=SIMPLIFY_AGGRESSION
            )
        except Exception:  # an undecimatable mesh stays as it is
            continue
        if abs(simple.area / mesh.area - 1.0) <= SIMPLIFY_AREA_RTOL:
            out[i] = simple
    return out
