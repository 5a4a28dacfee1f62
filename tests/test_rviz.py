"""rviz as a ROS user starts it: `roslaunch tb3_sim_bullet turtlebot3_stage_2.launch lockstep:=true rviz:=true` on an X
server (Xvfb), the simulator driven by `rostopic pub /cmd_vel`; the screenshot must show the scan (its flat green) and
the robot model (its greys), which a frame taken before the simulator published anything does not. The shipped
config is used with one change: no grid (its lines are grey too)."""
import os
import shutil
import subprocess
import time

import numpy as np
import pytest
from PIL import Image

from rosharness import WORKSPACE, RosMaster, start_node, stop_process, wait_for_service
from test_eval_xvfb import display  # noqa: F401  (the Xvfb fixture)

pytestmark = pytest.mark.skipif(not all(shutil.which(t) for t in ("Xvfb", "import", "xwininfo", "rviz")),
                                reason="needs Xvfb, ImageMagick, xwininfo and rviz")
BACKGROUND = np.array([48, 48, 48])  # the shipped config's background
SHIPPED = WORKSPACE / "src" / "tb3_sim_bullet" / "rviz" / "turtlebot3_stage.rviz"


def shoot(display, path):
    subprocess.run(["import", "-display", display, "-window", "root", str(path)], check=True, timeout=60)
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def render_area(img):
    """Bounding box of the background-coloured pixels: rviz's 3D view."""
    bg = np.all(np.abs(img - BACKGROUND) <= 2, axis=2)
    ys, xs = np.nonzero(bg.mean(axis=1) > 0.3)[0], np.nonzero(bg.mean(axis=0) > 0.3)[0]
    assert len(xs) > 200 and len(ys) > 200, "no rviz 3D view (background colour) on the screen"
    return ys.min(), ys.max() + 1, xs.min(), xs.max() + 1


def counts(img, box):
    y0, y1, x0, x1 = box
    view = img[y0:y1, x0:x1]
    r, g, b = view[..., 0], view[..., 1], view[..., 2]
    green = (g >= 200) & (g - r >= 60) & (g - b >= 60)  # the flat 0;255;0, as lit and blended by rviz
    spread = view.max(axis=2) - view.min(axis=2)
    level = view.mean(axis=2)
    grey = (spread <= 12) & (np.abs(level - BACKGROUND[0]) > 12) & (level < 200)  # the URDF's greys, lit
    return int(green.sum()), int(grey.sum())


def test_rviz_shows_robot_model_and_scan(tmp_path, display):  # noqa: F811
    master = RosMaster().start()
    env = dict(master.env, DISPLAY=display)
    config = tmp_path / "no_grid.rviz"
    text = SHIPPED.read_text()
    assert "Name: Grid\n      Enabled: true" in text
    config.write_text(text.replace("Name: Grid\n      Enabled: true", "Name: Grid\n      Enabled: false"))
    sim = pub = None
    try:
        sim = start_node(["roslaunch", "--wait", "tb3_sim_bullet", "turtlebot3_stage_2.launch", "lockstep:=true",
                          "rviz:=true", f"rviz_config:={config}"], master, log_name="sim_rviz", env=env)
        wait_for_service(master, "/gazebo/reset_simulation", timeout=60, proc=sim)
        deadline = time.monotonic() + 90
        while "RViz" not in subprocess.run(["xwininfo", "-root", "-tree", "-display", display], capture_output=True,
                                           text=True, timeout=10).stdout:
            assert time.monotonic() < deadline, "no rviz window within 90 s"
            assert sim.poll() is None
            time.sleep(0.5)
        # rviz subscribes after the simulator's start-up messages: until a command comes, it has no tf from odom
        # and no scan, so its view holds nothing but the grid
        box, before = None, None
        deadline = time.monotonic() + 60
        while box is None:
            try:
                before = shoot(display, tmp_path / "before.png")
                box = render_area(before)
            except AssertionError:
                assert time.monotonic() < deadline, "rviz never drew its 3D view"
                time.sleep(1)
        green0, grey0 = counts(before, box)
        assert green0 == 0 and grey0 < 100, f"before any message: {green0} scan pixels, {grey0} robot pixels"
        pub = subprocess.Popen(["rostopic", "pub", "-r", "5", "/cmd_vel", "geometry_msgs/Twist", "{}"], env=master.env,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.monotonic() + 90
        while True:
            after = shoot(display, tmp_path / "after.png")
            green, grey = counts(after, box)
            if green >= 30 and grey >= grey0 + 150:
                break
            assert time.monotonic() < deadline, (f"after 90 s of commands: {green} scan pixels, {grey} robot-grey "
                                                 f"pixels (before: {grey0}); see {tmp_path}/after.png")
            time.sleep(1)
    finally:
        if pub is not None:
            stop_process(pub)
        if sim is not None:
            stop_process(sim)
        master.stop()
