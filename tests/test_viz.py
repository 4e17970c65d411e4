"""Replay pages, the live replay, and plots."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import excite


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
    from excite.viz import _frames, _new_viewer, close_viewer, frame_camera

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
    assert "<title>gautier_khalil_3r: exciting trajectory, 32 segments, 36.8 s" in text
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


def test_a_ur5_page_fits_in_5_mb(tmp_path, ur5, ur5_trajectory):
    """Meshes once (0.1 loaded them twice), simplified and fewer frames when needed."""
    page = excite.export_html(ur5, ur5_trajectory, tmp_path / "ur5.html")
    assert page.stat().st_size < 5e6
    assert "<title>ur5: exciting trajectory" in page.read_text()[:20000]


def test_replay_plays_and_closes(paper_robot, paper_base, capsys):
    from excite.viz import close_viewer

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


def test_plots(paper_robot, paper_base, paper_trajectory):
    import matplotlib

    matplotlib.use("Agg")
    fig = excite.plot_trajectory(paper_trajectory, paper_robot.limits)
    assert len(fig.axes) == 9
    fig = excite.plot_condition_vs_rows([15, 30], [1, 2], [3, 4], [5, 6], [1, 1])
    assert fig.axes[0].get_xscale() == "log"
    log = excite.simulate(paper_robot, paper_trajectory, rate=200.0)
    ident = excite.identify(paper_robot, paper_base, log, paper_trajectory)
    fig = excite.plot_identification(ident, paper_base.values(paper_robot))
    assert [t.get_text() for t in fig.axes[1].get_xticklabels()] == list(paper_base.names)
    assert fig.axes[1].get_ylabel() == "(estimate - truth) / σ"
    fig = excite.plot_trajectory(paper_trajectory, paper_robot.limits)
    assert fig.axes[0].get_ylabel().endswith("q (rad | m)")
