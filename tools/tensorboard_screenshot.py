#!/usr/bin/env python3
"""A PNG of TensorBoard showing a folder's trainings (the README's sweep screenshot), made headless.

    .venv/bin/python tools/tensorboard_screenshot.py training/sweeps/tiny docs/images/tensorboard_sweep.png

Serves `tensorboard --logdir LOGDIR` on a free loopback port, waits (at most --timeout s) until it lists the runs,
has headless Chromium (Debian's `chromium`, tools/apt-packages.txt) take a screenshot of its Scalars dashboard
filtered to the reward and average max Q, then stops the TensorBoard it started.
"""
from __future__ import annotations

import argparse
import json
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

VENV_BIN = Path(sys.executable).parent


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for_runs(url: str, timeout: float) -> list:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(f"{url}/data/runs", timeout=5) as r:
                runs = json.loads(r.read())
            if runs:
                return runs
        except OSError:
            pass
        time.sleep(1)
    raise SystemExit(f"tensorboard_screenshot: TensorBoard at {url} listed no runs within {timeout:.0f} s")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("logdir", type=Path)
    ap.add_argument("png", type=Path)
    ap.add_argument("--tags", default="reward|average_max", help="the dashboard's tag filter (a regex)")
    ap.add_argument("--size", default="1400,860", help="window width,height in pixels")
    ap.add_argument("--timeout", type=float, default=120.0)
    a = ap.parse_args(argv)
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if not chromium:
        raise SystemExit("tensorboard_screenshot: no chromium; apt-get install chromium (make setup installs it)")
    port = free_port()
    url = f"http://127.0.0.1:{port}"
    tb = subprocess.Popen([str(VENV_BIN / "tensorboard"), "--logdir", str(a.logdir), "--host", "127.0.0.1",
                           "--port", str(port)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        runs = wait_for_runs(url, a.timeout)
        a.png.parent.mkdir(parents=True, exist_ok=True)
        page = f"{url}/?darkMode=false#scalars&tagFilter={urllib.request.quote(a.tags, safe='')}&_smoothingWeight=0.6"
        subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                        f"--window-size={a.size}", "--virtual-time-budget=20000", f"--screenshot={a.png.resolve()}",
                        page], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=a.timeout, check=True)
    finally:
        tb.terminate()
        try:
            tb.wait(20)
        except subprocess.TimeoutExpired:
            tb.kill()
            tb.wait(10)
    if not a.png.is_file() or a.png.stat().st_size < 10_000:
        raise SystemExit(f"tensorboard_screenshot: chromium wrote no screenshot to {a.png}")
    print(f"{a.png}: TensorBoard of {a.logdir} ({len(runs)} runs)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
