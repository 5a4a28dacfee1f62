"""The real window on an X server (Xvfb on a free display), started as a user would, screenshotted with ImageMagick."""
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

import evalfixtures as fx

NODE = Path(__file__).resolve().parents[1] / "src" / "tb3_eval_gui" / "nodes" / "tb3_eval_gui"
TITLE = "tb3_eval_gui: model evaluation"
W, H = 1280, 1024

pytestmark = pytest.mark.skipif(not all(shutil.which(t) for t in ("Xvfb", "import", "identify", "xwininfo")),
                                reason="needs Xvfb, ImageMagick and xwininfo")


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


def test_window_on_x_server(tmp_path, display):
    a, b = fx.two_runs(tmp_path, 6)
    env = {k: v for k, v in os.environ.items() if not k.startswith("QT_")}
    env.update(DISPLAY=display, PATH=f"{Path(sys.executable).parent}:{env.get('PATH', '/usr/bin:/bin')}",
               PYTHONPATH="")  # the node finds its own package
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
