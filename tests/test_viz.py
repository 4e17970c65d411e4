"""Replay pages, the live replay, and plots."""

from __future__ import annotations

import dataclasses
import os
import re
import shutil
import subprocess
import sys
from html import escape as html_escape

import numpy as np
import pytest

import excite
from excite.identification.identification import RIGID_FIT


def test_import_excite_imports_neither_meshcat_nor_matplotlib():
    heavy = "('meshcat', 'matplotlib', 'cvxpy')"
    code = f"import sys, excite; print([m for m in {heavy} if m in sys.modules])"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def chromium_screenshot(page, png, tmp_path, budget_ms=5000):
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed (.ci/run installs Debian's chromium)")
        pytest.skip("chromium is not installed")
    profile = tmp_path / f"profile-{png.stem}"
    command = [
        browser, "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run",
        f"--user-data-dir={profile}", "--window-size=800,600",
        f"--virtual-time-budget={budget_ms}",
        f"--screenshot={png}", page.as_uri(),
    ]  # fmt: skip
    subprocess.run(command, capture_output=True, timeout=180, check=False)
    assert png.is_file(), "chromium wrote no screenshot"
    from PIL import Image

    return np.asarray(Image.open(png).convert("RGB"), dtype=int)


def _blank_page(robot, traj, fps, tmp_path):
    """The page's view without the robot: the same camera, fitted to the same motion."""
    from excite.view.viz import _frames, _new_viewer, close_viewer, frame_camera

    viewer = _new_viewer()
    try:
        configurations = robot.configuration(traj.sample(_frames(traj, fps, 1.0))[0])
        frame_camera(viewer, robot, configurations)
        empty = tmp_path / "empty.html"
        empty.write_text(viewer.static_html())
    finally:
        close_viewer(viewer)
    return empty


def test_exported_page_draws_the_whole_robot_all_along(tmp_path, paper_robot, paper_trajectory):
    """Headless Chromium at three moments of the animation: the robot is drawn, and
    no drawn pixel touches the picture's border (the whole robot stays in view); the
    title names the robot and the trajectory."""
    page = excite.export_html(paper_robot, paper_trajectory, tmp_path / "replay.html", fps=10)
    text = page.read_text()
    assert text.lstrip().lower().startswith("<!doctype html") or "<html" in text[:500].lower()
    traj = paper_trajectory  # the title's figures: the trajectory's own, as the page has them
    title = f"gautier_khalil_3r: exciting trajectory, {traj.segments} segments, "
    assert f"<title>{title}{traj.duration:.1f} s (excite)</title>" in text
    blank = chromium_screenshot(_blank_page(paper_robot, paper_trajectory, 10, tmp_path),
                                tmp_path / "empty.png", tmp_path)  # fmt: skip
    for moment in (3000, 12000, 25000):
        drawn = chromium_screenshot(page, tmp_path / f"replay-{moment}.png", tmp_path, moment)
        assert drawn.shape == blank.shape
        changed = np.any(np.abs(drawn - blank) > 40, axis=2)
        assert changed.mean() > 0.01, f"t = {moment} ms: only {changed.mean():.2%} drawn"
        border = np.concatenate([changed[:4].ravel(), changed[-4:].ravel(),
                                 changed[:, :4].ravel(), changed[:, -4:].ravel()])  # fmt: skip
        assert border.mean() < 0.002, f"t = {moment} ms: the robot leaves the picture"


def page_commands(html):
    """The meshcat commands embedded in a static page, decoded."""
    import base64

    import umsgpack

    from excite.view.viz import _BLOB

    return [umsgpack.unpackb(base64.b64decode(blob)) for blob in _BLOB.findall(html)]


def page_meshes(html):
    """The robot's meshes in a page: (node path, file format, triangles of an STL)."""
    meshes = []
    for command in page_commands(html):
        if command["type"] == "set_object" and "/visuals/" in command["path"]:
            geometry = command["object"]["geometries"][0]
            triangles = (
                (len(geometry["data"].data) - 84) // 50 if geometry["format"] == "stl" else None
            )
            meshes.append((command["path"], geometry["format"], triangles))
    return meshes


def pinned_screenshot(page, seconds, tmp_path, budget_ms=3000):
    """A screenshot of the page with meshcat's animation held at ``seconds`` (its own
    Animator.seek, every 20 ms: headless Chromium's virtual time does not pin the
    animation's clock, and a static transform arriving after a seek that changes nothing
    would win; so each round seeks to 0 first)."""
    script = ("<script>setInterval(() => { viewer.animator.pause(); viewer.animator.seek(0); "
              f"viewer.animator.seek({seconds!r}); }}, 20);</script>")  # fmt: skip
    html = page.read_text()
    assert html.count("</body>") == 1
    pinned = tmp_path / f"{page.stem}-at-{seconds:.3f}.html"
    pinned.write_text(html.replace("</body>", script + "</body>"))
    return chromium_screenshot(pinned, pinned.with_suffix(".png"), tmp_path, budget_ms)


def project(points, view, shape):
    """Pixel (column, row) of scene points through meshcat's camera as frame_camera set it:
    a perspective camera at view.eye looking at the origin, z up, CAMERA_FOV high."""
    from excite.view.viz import CAMERA_FOV, _camera_axes

    height, width = shape
    right, up, back = _camera_axes()
    relative = points - view.eye
    depth = -(relative @ back)
    assert (depth > 0).all(), "a point behind the camera"
    focal = 1.0 / np.tan(np.radians(CAMERA_FOV / 2))
    column = (1 + focal * (relative @ right) / depth * height / width) / 2 * width
    row = (1 - focal * (relative @ up) / depth) / 2 * height
    return np.stack([column, row], axis=-1)


class Silhouettes:
    """The UR5's visual meshes drawn flat where Pinocchio's forward kinematics puts them,
    through the page's camera. The triangles are the mesh files' as trimesh reads them:
    coal's (Pinocchio's) vertices are the same points, but its triangles of a DAE mesh in
    several parts are scrambled (the second part's index the first part's vertices)."""

    def __init__(self, robot):
        import trimesh
        from scipy.spatial import cKDTree

        self.robot = robot
        self.meshes = []
        for geometry in robot.visual_model.geometryObjects:
            mesh = trimesh.load(geometry.meshPath, force="mesh")
            vertices = np.asarray(mesh.vertices) * geometry.meshScale
            pinocchio = np.asarray(geometry.geometry.vertices())
            for a, b in ((pinocchio, vertices), (vertices, pinocchio)):
                gap = cKDTree(b).query(a)[0].max()
                assert gap < 1e-6, f"{geometry.name}: trimesh and Pinocchio differ by {gap} m"
            self.meshes.append((vertices, np.asarray(mesh.faces)))
        self.triangles = [len(faces) for _, faces in self.meshes]

    def placed(self, config):
        """Each geometry's vertices in the robot's world at ``config``."""
        import pinocchio as pin

        model, visual = self.robot.model, self.robot.visual_model
        data, geometry_data = model.createData(), visual.createData()
        pin.forwardKinematics(model, data, config)
        pin.updateGeometryPlacements(model, data, visual, geometry_data)
        return [
            vertices @ np.asarray(placed.rotation).T + np.asarray(placed.translation)
            for (vertices, _), placed in zip(self.meshes, geometry_data.oMg, strict=True)
        ]

    def masks(self, config, view, shape):
        """Each geometry's silhouette, (h, w) booleans, by geometry name."""
        from PIL import Image, ImageDraw

        out = {}
        names = [geometry.name for geometry in self.robot.visual_model.geometryObjects]
        for name, vertices, (_, triangles) in zip(names, self.placed(config), self.meshes,
                                                  strict=True):  # fmt: skip
            pixels = project(vertices + view.offset, view, shape)
            image = Image.new("1", (shape[1], shape[0]))
            draw = ImageDraw.Draw(image)
            for corners in pixels[triangles]:
                draw.polygon([tuple(corner) for corner in corners], fill=1, outline=1)
            out[name] = np.asarray(image)
        return out


def saturated(picture):
    """The pixels in a flat link colour (not grey, not black)."""
    return (picture.max(axis=-1) - picture.min(axis=-1)) > 120


def link_labels(picture, colours):
    """Per pixel: the index of the flat link colour it shows (within 60 of 255 in every
    channel), -1 for the black background, -2 for anything else (grid, edges)."""
    palette = 255 * np.array(colours)
    distance = np.abs(picture[:, :, None, :] - palette[None, None]).max(axis=-1)
    labels = np.where(distance.min(axis=-1) < 60, distance.argmin(axis=-1), -2)
    labels[picture.max(axis=-1) < 30] = -1
    return labels


@pytest.fixture(scope="module")
def ur5_silhouettes(ur5):
    return Silhouettes(ur5)


@pytest.fixture(scope="module")
def ur5_motion(ur5):
    """A short UR5 motion through three spread-out points (deterministic, 4.4 s)."""
    points = [[0.5, -1.2, 1.5, -0.8, 1.0, 0.3], [-0.8, -2.0, 0.6, -1.8, -0.5, 1.2],
              [1.2, -0.6, 2.0, 0.5, 0.8, -0.9]]  # fmt: skip
    return excite.interpolate(ur5, points, np.zeros((3, 6)))


FPS = 10.0


@pytest.fixture(scope="module")
def ur5_pictures(ur5, ur5_motion, ur5_silhouettes, tmp_path_factory):
    """The UR5 page in flat link colours, its meshes decimated (7.3 MB with them whole;
    max_mb = 3 cuts them to a third, as 5 MB does for a 114 s design), screenshotted at
    the frames where the motion's picture reaches farthest left, right, up and down
    (Pinocchio's placement of the meshes projected at every frame: ``extents``, (k, 4),
    the least and greatest column, the least and greatest row)."""
    from excite.view.viz import _export, _frames, _view

    tmp_path = tmp_path_factory.mktemp("ur5_flat")
    page = _export(ur5, ur5_motion, tmp_path / "flat.html", fps=FPS, max_mb=3.0, flat=True)
    times = _frames(ur5_motion, FPS, 1.0)
    configurations = ur5.configuration(ur5_motion.sample(times)[0])
    view = _view(ur5, configurations)
    silhouettes = ur5_silhouettes
    shape = (600, 800)
    extents = []
    for config in configurations:
        pixels = project(np.concatenate(silhouettes.placed(config)) + view.offset, view, shape)
        extents.append([*pixels.min(axis=0), *pixels.max(axis=0)])
    extents = np.array(extents)[:, [0, 2, 1, 3]]
    farthest = [*np.argmin(extents[:, [0, 2]], axis=0), *np.argmax(extents[:, [1, 3]], axis=0)]
    frames: list[int] = []
    for k in sorted(set(farthest)):  # one of two neighbouring frames is enough
        frames += [int(k)] if not frames or k > frames[-1] + 1 else []
    pictures = {k: pinned_screenshot(page, k / FPS, tmp_path) for k in frames}
    return page, view, configurations, silhouettes, pictures, extents


def check_links_in_place(robot, picture, config, view, silhouettes, where):
    """Every link's pixels are where Pinocchio's placement of its meshes projects (3
    pixels' slack, for the edges), and no part of its silhouette is background (drawn by
    it or by a link in front). Returns the pixels each link shows."""
    from scipy import ndimage

    from excite.view.viz import _flat_colours

    colours = _flat_colours(robot)
    links = list(dict.fromkeys(colours.values()))
    labels = link_labels(picture, links)
    masks = silhouettes.masks(config, view, picture.shape[:2])
    shown = {}
    for index, colour in enumerate(links):
        names = [name for name, c in colours.items() if c == colour]
        expected = np.logical_or.reduce([masks[name] for name in names])
        drawn = labels == index
        outside = drawn & ~ndimage.binary_dilation(expected, iterations=3)
        core = ndimage.binary_erosion(expected, iterations=2)
        assert core.sum() > 50, f"{where}, {names}: the link is out of view"
        assert outside.sum() <= 0.05 * drawn.sum(), (
            f"{where}, {names}: {outside.sum()} of its {drawn.sum()} pixels are away "
            "from where Pinocchio puts it"
        )
        hole = (core & (labels == -1)).mean() / core.mean()
        assert hole < 0.01, f"{where}, {names}: {hole:.1%} of its silhouette is not drawn"
        shown[tuple(names)] = int(drawn.sum())
    return shown


def test_a_simplified_ur5_page_draws_every_link_where_pinocchio_puts_it(ur5, ur5_pictures):
    """The page above max_mb (its meshes decimated) in headless Chromium, held at the
    frames where the motion reaches farthest, each link in its own flat colour."""
    page, view, configurations, silhouettes, pictures, _ = ur5_pictures
    meshes = page_meshes(page.read_text())
    assert [f for _, f, _ in meshes] == ["stl"] * 7
    kept = np.array([n for _, _, n in meshes]) / silhouettes.triangles
    assert (kept < 0.9).all(), f"shares of the triangles kept: {kept}"
    assert page.stat().st_size < 5e6
    shown = [check_links_in_place(ur5, picture, configurations[k], view, silhouettes,
                                  f"frame {k}") for k, picture in pictures.items()]  # fmt: skip
    for link in shown[0]:
        assert max(s[link] for s in shown) > 100, f"{link} is never seen"


def test_an_unsimplified_ur5_page_draws_every_link_where_pinocchio_puts_it(
    tmp_path, ur5, ur5_motion, ur5_pictures
):
    """The same with the meshes whole (max_mb above the page), sent as STL: meshcat 0.3
    draws only some parts of the URDF's DAE meshes (their materials differ)."""
    from excite.view.viz import _export

    _, view, configurations, silhouettes, pictures, _ = ur5_pictures
    page = _export(ur5, ur5_motion, tmp_path / "whole.html", fps=FPS, max_mb=50.0, flat=True)
    meshes = page_meshes(page.read_text())
    assert [(f, n) for _, f, n in meshes] == [("stl", n) for n in silhouettes.triangles]
    k = max(pictures)
    picture = pinned_screenshot(page, k / FPS, tmp_path, budget_ms=5000)
    check_links_in_place(ur5, picture, configurations[k], view, silhouettes, f"frame {k}")


def test_the_ur5_motion_fills_the_frame_without_leaving_it(ur5_pictures):
    """Over the frames where the motion reaches farthest, the drawn robot spans most of
    the picture's height or width and never comes within 4 pixels of its border; every
    frame's projection (not only those) stays inside with room."""
    _, _, _, _, pictures, extents = ur5_pictures
    drawn = np.logical_or.reduce([saturated(p) for p in pictures.values()])
    rows, columns = np.nonzero(drawn)
    height, width = drawn.shape
    spans = ((rows.max() - rows.min() + 1) / height, (columns.max() - columns.min() + 1) / width)
    assert max(spans) > 0.8, (
        f"the motion spans {spans[0]:.0%} of the height, {spans[1]:.0%} of the width"
    )
    assert rows.min() >= 4 and columns.min() >= 4
    assert rows.max() < height - 4 and columns.max() < width - 4
    assert extents[:, 0].min() > 4 and extents[:, 1].max() < width - 4
    assert extents[:, 2].min() > 4 and extents[:, 3].max() < height - 4


def test_the_floor_grid_is_under_the_ur5s_base(ur5, ur5_pictures):
    """The grid's transform in the page is the view's floor: under the base's origin, at
    the lowest point of the robot's geometry at rest; in the picture, its lines are where
    that floor projects, below the base."""
    import pinocchio as pin
    from scipy import ndimage

    page, view, _, silhouettes, pictures, _ = ur5_pictures
    grids = [c["matrix"] for c in page_commands(page.read_text())
             if c["type"] == "set_transform" and c["path"] == "/Grid"]  # fmt: skip
    assert len(grids) == 1
    floor = np.array(grids[0]).reshape(4, 4).T  # three.js matrices are column-major
    np.testing.assert_allclose(floor, view.floor, atol=1e-12)
    rest = np.concatenate(silhouettes.placed(pin.neutral(ur5.model)))
    foot = floor[:3, 3] - view.offset  # the grid's centre in the robot's world
    np.testing.assert_allclose(foot[:2], 0.0, atol=1e-12)  # under the base's origin
    assert foot[2] == pytest.approx(rest[:, 2].min(), abs=1e-3)  # at its lowest point
    half = 10 * floor[0, 0]
    for k, picture in pictures.items():
        grey = (picture.max(axis=-1) - picture.min(axis=-1) < 30) & (picture.max(axis=-1) > 40)
        near = ndimage.binary_dilation(grey, structure=np.ones((3, 3)))  # within a pixel
        along = np.linspace(-half, half, 400)
        lines = np.concatenate([np.stack([along, np.zeros(400), np.zeros(400)], -1),
                                np.stack([np.zeros(400), along, np.zeros(400)], -1)])  # fmt: skip
        pixels = project(lines + floor[:3, 3], view, picture.shape[:2]).round().astype(int)
        inside = ((pixels >= 2) & (pixels < [picture.shape[1] - 2, picture.shape[0] - 2])).all(-1)
        column, row = pixels[inside].T
        free = ~saturated(picture)[row, column]  # not hidden by the robot
        hit = near[row, column][free].mean()
        assert free.sum() > 200 and hit > 0.9, f"frame {k}: {hit:.0%} of the grid's axes drawn"
        base = project(view.offset[None], view, picture.shape[:2])[0]
        under = project(floor[:3, 3][None], view, picture.shape[:2])[0]
        assert under[1] > base[1]  # the grid's centre is drawn below the base's origin


def test_a_ur5_page_fits_in_5_mb_and_draws_the_robot_where_pinocchio_puts_it(
    tmp_path, ur5, ur5_trajectory, ur5_silhouettes
):
    """Meshes once (0.1 loaded them twice), simplified and fewer frames when needed: the
    user's case. Held at the middle frame, the pixels that differ from the same view
    without the robot are the projection of Pinocchio's placement of the meshes."""
    from scipy import ndimage

    from excite.view.viz import _frames, _view

    page = excite.export_html(ur5, ur5_trajectory, tmp_path / "ur5.html")
    assert page.stat().st_size < 5e6
    html = page.read_text()
    assert "<title>ur5: exciting trajectory" in html[:20000]
    (fps,) = {a["clip"]["fps"] for c in page_commands(html) if c["type"] == "set_animation"
              for a in c["animations"]}  # fmt: skip
    configurations = ur5.configuration(ur5_trajectory.sample(_frames(ur5_trajectory, fps, 1.0))[0])
    view = _view(ur5, configurations)
    k = len(configurations) // 2
    picture = pinned_screenshot(page, k / fps, tmp_path)
    blank = chromium_screenshot(_blank_page(ur5, ur5_trajectory, fps, tmp_path),
                                tmp_path / "blank.png", tmp_path)  # fmt: skip
    drawn = np.any(np.abs(picture - blank) > 40, axis=2)
    masks = ur5_silhouettes.masks(configurations[k], view, picture.shape[:2])
    expected = np.logical_or.reduce(list(masks.values()))
    outside = drawn & ~ndimage.binary_dilation(expected, iterations=3)
    core = ndimage.binary_erosion(expected, iterations=2)
    assert outside.sum() <= 0.02 * drawn.sum(), f"{outside.sum()} of {drawn.sum()} pixels astray"
    # where a grid line runs in the blank view, a light grey robot may not differ from it
    grid = ndimage.binary_dilation(blank.max(axis=2) - blank.min(axis=2) < 40)
    hole = (core & ~drawn & ~grid).sum() / (core & ~grid).sum()
    assert hole < 0.02, f"{hole:.1%} of the robot's silhouette is not drawn"


def test_replay_plays_and_closes(paper_robot, paper_base, capsys):
    from excite.view.viz import close_viewer

    traj = excite.interpolate(paper_robot, [[0.3, 0.2, -0.4]], [[0.0, 0.5, 0.0]])
    viz = excite.replay(paper_robot, traj, speed=50.0, fps=20.0)
    try:
        assert "meshcat: http://127.0.0.1:" in capsys.readouterr().out
        assert viz.model.nv == 3
    finally:
        close_viewer(viz.viewer)


def test_replay_checks_its_arguments(paper_robot, paper_trajectory, ur5):
    with pytest.raises(excite.OptionError, match="speed: expected a positive factor"):
        excite.replay(paper_robot, paper_trajectory, speed=0.0)
    with pytest.raises(excite.OptionError, match="traj: made for joints"):
        excite.export_html(ur5, paper_trajectory, "never.html")


def placed_commands(html):
    """A page's set_transform matrices (4, 4) and set_object objects, by node path, and
    its set_property values, by (path, property)."""
    commands = page_commands(html)
    transforms = {c["path"]: np.array(c["matrix"]).reshape(4, 4).T  # column-major
                  for c in commands if c["type"] == "set_transform"}  # fmt: skip
    objects = {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}
    properties = {(c["path"], c["property"]): c["value"] for c in commands
                  if c["type"] == "set_property"}  # fmt: skip
    return transforms, objects, properties


def test_a_page_draws_the_floor_and_the_obstacles_of_the_trajectorys_environment(
    tmp_path, paper_robot
):
    """A trajectory given an environment (no design): the grid lies at its floor, in the
    base frame (not at the robot's lowest point at rest, -0.74 m), each obstacle is a
    semi-transparent meshcat primitive under environment/<name> at its placement, the
    node placed like the robot's; no floor, no grid; no environment, as before. The paper
    robot has no collision geometry: no clearance in the title."""
    from excite.collision import Box, Cylinder, Environment, Sphere
    from excite.view._environment import OBSTACLE_COLOUR, OBSTACLE_OPACITY
    from excite.view.viz import _geometry_points

    traj = excite.interpolate(paper_robot, [[0.3, 0.2, -0.4]], [[0.0, 0.5, 0.0]])
    obstacles = (Box(center=(0.5, 0.0, 0.2), size=(0.1, 0.2, 0.3)),
                 Sphere(center=(-0.3, 0.2, 0.4), radius=0.05, name="ball"),
                 Cylinder(center=(0.0, 0.4, 0.1), radius=0.05, length=0.3, rpy=(0.3, 0.2, 0.1),
                          name="post"))  # fmt: skip
    environment = Environment(floor=-0.1, obstacles=obstacles, clearance=0.02)
    kept = dataclasses.replace(traj, environment=environment)
    html = excite.export_html(paper_robot, kept, tmp_path / "env.html", fps=5).read_text()
    transforms, objects, properties = placed_commands(html)
    base = transforms[f"/meshcat/{paper_robot.name}"]  # the base frame in the scene
    np.testing.assert_allclose(transforms["/meshcat/environment"], base, atol=1e-12)
    floor = transforms["/Grid"]
    assert _geometry_points(paper_robot, None)[:, 2].min() < -0.5  # today's floor is lower
    np.testing.assert_allclose(floor[:3, 3] - base[:3, 3], [0.0, 0.0, -0.1], atol=1e-12)
    assert properties[("/Grid", "visible")] is True
    drawn = {path: obj["geometries"][0] for path, obj in objects.items()
             if path.startswith("/meshcat/environment/")}  # fmt: skip
    assert sorted(drawn) == ["/meshcat/environment/ball", "/meshcat/environment/box",
                             "/meshcat/environment/post"]  # fmt: skip
    box, ball, post = (drawn[f"/meshcat/environment/{n}"] for n in ("box", "ball", "post"))
    assert box["type"] == "BoxGeometry"
    assert [box["width"], box["height"], box["depth"]] == pytest.approx([0.1, 0.2, 0.3])
    assert (ball["type"], ball["radius"]) == ("SphereGeometry", pytest.approx(0.05))
    assert post["type"] == "CylinderGeometry"
    assert (post["radiusTop"], post["height"]) == (pytest.approx(0.05), pytest.approx(0.3))
    for obstacle in obstacles:
        path = f"/meshcat/environment/{obstacle.name}"
        (material,) = objects[path]["materials"]
        assert material["color"] == OBSTACLE_COLOUR and material["transparent"]
        assert material["opacity"] == pytest.approx(OBSTACLE_OPACITY)
        placement = obstacle.placement()
        np.testing.assert_allclose(transforms[path][:3, 3], placement.translation, atol=1e-12)
        if isinstance(obstacle, Cylinder):  # meshcat's runs along its y axis: the post's z
            axis = transforms[path][:3, 1]
            np.testing.assert_allclose(axis, placement.rotation[:, 2], atol=1e-12)
        else:
            np.testing.assert_allclose(transforms[path][:3, :3], placement.rotation, atol=1e-12)
    title = f"<title>gautier_khalil_3r: exciting trajectory, {traj.segments} segments, "
    assert f"{title}{traj.duration:.1f} s (excite)</title>" in html
    assert "excite-clearance" not in html

    no_floor = dataclasses.replace(traj, environment=dataclasses.replace(environment, floor=None))
    html = excite.export_html(paper_robot, no_floor, tmp_path / "sky.html", fps=5).read_text()
    _, objects, properties = placed_commands(html)
    assert properties[("/Grid", "visible")] is False
    assert "/meshcat/environment/post" in objects
    html = excite.export_html(paper_robot, traj, tmp_path / "none.html", fps=5).read_text()
    transforms, objects, properties = placed_commands(html)
    assert not [p for p in [*transforms, *objects] if p.startswith("/meshcat/environment")]
    assert ("/Grid", "visible") not in properties
    lowest = _geometry_points(paper_robot, None)[:, 2].min()
    base = transforms[f"/meshcat/{paper_robot.name}"]
    assert transforms["/Grid"][2, 3] - base[2, 3] == pytest.approx(lowest, abs=1e-12)


def test_a_ur5_page_marks_the_instant_of_least_clearance(tmp_path, ur5):
    """A short UR5 motion (from the upright pose: at q = 0 the UR5 lies on the floor)
    given a floor and a box: the page's title and caption give the trajectory's least
    clearance, computed as Trajectory.clearance does, and the caption's button seeks the
    animation to that instant; a given clearance is shown as it is."""
    from excite.collision import Box, Environment
    from excite.view._environment import clearance_line

    upright = [0.0, -1.57, 0.0, -1.57, 0.0, 0.0]
    traj = excite.interpolate(ur5, [[0.4, -1.2, 0.8, -1.2, 0.3, 0.5]], np.zeros((1, 6)),
                              start=upright, end=upright)  # fmt: skip
    crate = Box(center=(0.5, 0.0, 0.2), size=(0.1, 0.1, 0.1), name="crate")
    traj = dataclasses.replace(traj, environment=Environment(0.0, (crate,), 0.02))
    clearance = traj.clearance(ur5)
    assert 0.0 <= clearance.time <= traj.duration
    line = clearance_line(clearance)
    assert line is not None
    bound = "" if clearance.exact else "about "
    assert line.startswith(f"least clearance {bound}{clearance.distance:.3g} m at t = "
                           f"{clearance.time:.2f} s ({' - '.join(clearance.pair)})")  # fmt: skip
    html = excite.export_html(ur5, traj, tmp_path / "ur5.html", fps=5, max_mb=50).read_text()
    head = f"ur5: exciting trajectory, {traj.segments} segments, {traj.duration:.1f} s"
    title = re.search("<title>(.*)</title>", html)
    assert title is not None and title.group(1) == html_escape(f"{head}; {line} (excite)")
    caption = re.search('<div id="excite-clearance"[^>]*>(.*?) <button', html)
    assert caption is not None and caption.group(1) == html_escape(line)
    assert f"viewer.animator.seek({clearance.time:.6f})" in html
    assert html.count("</body>") == 1

    given = dataclasses.replace(clearance, distance=0.5, time=0.25, pair=("forearm_link", "crate"),
                                required=0.02, ok=True, exact=True)  # fmt: skip
    html = excite.export_html(ur5, traj, tmp_path / "given.html", fps=5, max_mb=50,
                              clearance=given).read_text()  # fmt: skip
    assert "; least clearance 0.5 m at t = 0.25 s (forearm_link - crate) (excite)</title>" in html
    assert "viewer.animator.seek(0.250000)" in html


def test_replay_draws_the_environment_and_prints_the_least_clearance(paper_robot, capsys):
    from excite.collision import Environment, Sphere
    from excite.collision.clearance import Clearance
    from excite.view.viz import close_viewer

    traj = excite.interpolate(paper_robot, [[0.3, 0.2, -0.4]], [[0.0, 0.5, 0.0]])
    ball = Sphere(center=(0.3, 0.3, 0.3), radius=0.1, name="ball")
    traj = dataclasses.replace(traj, environment=Environment(None, (ball,), 0.02))
    given = Clearance(distance=0.0213, time=1.234, pair=("link2", "ball"), required=0.02,
                      ok=False, checks=10, step=0.0)  # fmt: skip
    viz = excite.replay(paper_robot, traj, speed=50.0, fps=20.0, clearance=given)
    try:
        out = capsys.readouterr().out
        assert ("least clearance 0.0213 m at t = 1.23 s (link2 - ball): COLLISION "
                "(required 0.02 m)\n") in out  # fmt: skip
        _, objects, properties = placed_commands(viz.viewer.static_html())
        assert objects["/meshcat/environment/ball"]["geometries"][0]["type"] == "SphereGeometry"
        assert properties[("/Grid", "visible")] is False
    finally:
        close_viewer(viz.viewer)


def test_plots(paper_robot, paper_base, paper_trajectory):
    import matplotlib

    matplotlib.use("Agg")
    fig = excite.plot_trajectory(paper_trajectory, paper_robot.limits)
    assert len(fig.axes) == 9
    fig = excite.plot_condition_vs_rows([15, 30], [1, 2], [3, 4], [5, 6], [1, 1])
    assert fig.axes[0].get_xscale() == "log"
    log = excite.simulate(paper_robot, paper_trajectory, rate=200.0)
    ident = excite.identify(paper_robot, paper_base, log, paper_trajectory, model="energy",
                            **RIGID_FIT)  # fmt: skip
    fig = excite.plot_identification(ident, paper_base.values(paper_robot))
    assert [t.get_text() for t in fig.axes[1].get_xticklabels()] == list(paper_base.names)
    assert fig.axes[1].get_ylabel() == "(estimate - truth) / σ"
    fig = excite.plot_trajectory(paper_trajectory, paper_robot.limits)
    assert fig.axes[0].get_ylabel().endswith("q (rad | m)")
