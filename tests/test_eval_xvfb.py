"""The real window on an X server (Xvfb on a free display), started as a user would, screenshotted with ImageMagick;
and `--screenshot`, offscreen and on Xvfb, checked pixel by pixel for each model's path."""
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import evalfixtures as fx

NODE = Path(__file__).resolve().parents[1] / "src" / "tb3_eval_gui" / "nodes" / "tb3_eval_gui"
TITLE = "tb3_eval_gui: model evaluation"
W, H = 1280, 1024

needs_x_tools = pytest.mark.skipif(not all(shutil.which(t) for t in ("Xvfb", "import", "identify", "xwininfo")),
                                   reason="needs Xvfb, ImageMagick and xwininfo")
needs_xvfb = pytest.mark.skipif(not shutil.which("Xvfb"), reason="needs Xvfb")


def stop(proc):
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)


@pytest.fixture
def display():
    r, w = os.pipe()
    xvfb = subprocess.Popen(["Xvfb", "-displayfd", str(w), "-screen", "0", f"{W}x{H}x24", "-nolisten", "tcp"],
                            pass_fds=(w,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(w)
    try:
        deadline = time.monotonic() + 20
        buf = b""
        while not buf.endswith(b"\n") and time.monotonic() < deadline:
            chunk = os.read(r, 16)
            if not chunk:
                break
            buf += chunk
        assert buf.strip().isdigit(), f"Xvfb did not report a display ({buf!r})"
        yield f":{buf.strip().decode()}"
    finally:
        os.close(r)
        stop(xvfb)


@needs_x_tools
def test_window_on_x_server(tmp_path, display):
    a, b = fx.two_runs(tmp_path, 6)
    env = {k: v for k, v in os.environ.items() if not k.startswith("QT_")}
    env.update(DISPLAY=display, PATH=f"{Path(sys.executable).parent}:{env.get('PATH', '/usr/bin:/bin')}",
               PYTHONPATH="")  # the node finds its own package (the .venv's python3 is first on PATH)
    log = open(tmp_path / "app.log", "w")
    app = subprocess.Popen([str(NODE), str(a), str(b)], env=env, stdout=log, stderr=subprocess.STDOUT)
    shot = tmp_path / "screen.png"
    try:
        deadline = time.monotonic() + 60
        colours = 0
        while time.monotonic() < deadline:
            assert app.poll() is None, (tmp_path / "app.log").read_text()
            tree = subprocess.run(["xwininfo", "-root", "-tree", "-display", display], capture_output=True,
                                  text=True, timeout=10).stdout
            if TITLE in tree:
                subprocess.run(["import", "-display", display, "-window", "root", str(shot)], check=True, timeout=30)
                w, h, colours = subprocess.run(["identify", "-format", "%w %h %k", str(shot)], capture_output=True,
                                               text=True, check=True, timeout=30).stdout.split()
                assert (int(w), int(h)) == (W, H)
                if int(colours) > 200:
                    break
            time.sleep(0.5)
        assert int(colours) > 200, f"screenshot looks blank ({colours} colours)"
        info = subprocess.run(["xwininfo", "-display", display, "-name", TITLE], capture_output=True, text=True,
                              timeout=10).stdout
        size = {k.strip(): int(v) for k, v in (ln.split(":") for ln in info.splitlines()
                                                if ln.strip().startswith(("Width:", "Height:")))}
        assert size["Width"] >= 1000 and size["Height"] >= 700, info  # the window's own 1250 x 820
    finally:
        stop(app)
        log.close()
    assert app.returncode is not None


SHOT_W, SHOT_H = 1000, 700
COLOURS = {"A": (0x1F, 0x77, 0xB4), "B": (0xFF, 0x7F, 0x0E)}  # the palette's first two colours, one per run


def line_runs(root):
    """Two runs whose episode 1 is a straight drive of 1.5 m: A along +x, B along +y (off the grid lines)."""
    a = fx.write_line_run(root / "A", "A", [1.0, 1.5], ["goal", "goal"], [10, 10], direction=(1.0, 0.0),
                          start=(-0.23, -0.27))
    b = fx.write_line_run(root / "B", "B", [1.0, 1.5], ["goal", "collision"], [10, 10], direction=(0.0, 1.0),
                          start=(-0.27, -0.23))
    return a, b


def run_screenshot(tmp_path, env, extra=()):
    a, b = line_runs(tmp_path)
    shot = tmp_path / "shot.png"
    env = dict(env, PATH=f"{Path(sys.executable).parent}:{env.get('PATH', '/usr/bin:/bin')}", PYTHONPATH="")
    r = subprocess.run([str(NODE), "--screenshot", str(shot), "--episode", "1", "--step", "4",
                        "--size", f"{SHOT_W}x{SHOT_H}", str(a), str(b), *extra], env=env, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == str(shot)
    return shot


def check_paths_in(shot):
    """The PNG has the window's size, and each run's colour forms a long straight line: A a row, B a column."""
    from PyQt5 import QtGui
    from tb3_eval_gui.render import ensure_app
    ensure_app()
    img = QtGui.QImage(str(shot))
    assert not img.isNull() and (img.width(), img.height()) == (SHOT_W, SHOT_H)
    img = img.convertToFormat(QtGui.QImage.Format_RGB888)
    ptr = img.constBits()
    ptr.setsize(img.bytesPerLine() * img.height())
    px = np.frombuffer(ptr, np.uint8).reshape(img.height(), img.bytesPerLine())[:, :3 * img.width()]
    px = px.reshape(img.height(), img.width(), 3).astype(int)
    assert len(np.unique(px.reshape(-1, 3), axis=0)) > 200  # not blank
    for name, axis in (("A", 1), ("B", 0)):
        mask = np.all(np.abs(px - np.array(COLOURS[name])) <= 10, axis=2)
        assert mask.sum() >= 150, f"{name}: only {mask.sum()} pixels of its path colour"
        longest = mask.sum(axis=axis).max()  # A: pixels in its fullest row; B: in its fullest column
        assert longest >= 100, f"{name}: no straight path drawn (longest line {longest} px)"


def test_screenshot_offscreen(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["QT_QPA_PLATFORM"] = "offscreen"
    check_paths_in(run_screenshot(tmp_path, env))


@needs_xvfb
def test_screenshot_on_xvfb(tmp_path, display):
    env = {k: v for k, v in os.environ.items() if not k.startswith("QT_")}
    env["DISPLAY"] = display
    check_paths_in(run_screenshot(tmp_path, env))


def test_screenshot_refuses_bad_requests(tmp_path):
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    a, b = line_runs(tmp_path)
    notes = tmp_path / "notes.png"
    notes.write_text("my notes")
    env["PATH"] = f"{Path(sys.executable).parent}:{env.get('PATH', '/usr/bin:/bin')}"
    for args, msg in (([str(notes)], "exists and is not a PNG; refusing to replace it"),
                      ([str(tmp_path / "x.png"), "--episode", "7"], "--episode 7: no such episode"),
                      ([str(tmp_path / "x.png"), "--episode", "1", "--step", "99"], "--step 99: episode 1 has steps 0 to"),
                      ([str(tmp_path / "x.jpg")], "must end in .png")):
        r = subprocess.run([str(NODE), "--screenshot", *args, str(a), str(b)], env=env, capture_output=True,
                           text=True, timeout=120)
        assert r.returncode == 2 and msg in r.stderr, r.stderr
    assert notes.read_text() == "my notes" and not (tmp_path / "x.png").exists()
