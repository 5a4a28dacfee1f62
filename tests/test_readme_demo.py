"""The README's promises: every command it shows exists, and the demo's code path runs end to end."""
import json
import re
import subprocess
import sys

import pytest

from tb3_sim_bullet.harness import WORKSPACE

README = (WORKSPACE / "README.md").read_text()


def shown_commands():
    blocks = re.findall(r"```sh\n(.*?)```", README, re.S)
    lines = [l.split("#")[0].strip().rstrip("&").strip() for b in blocks for l in b.splitlines()]
    inline = re.findall(r"`((?:make|rosrun|roslaunch|python -m) [^`]+)`", README)
    return [l for l in lines + inline if l]


def make_targets():
    text = (WORKSPACE / "Makefile").read_text()
    return set(re.findall(r"^([a-z][a-z_-]*):", text, re.M))


def check(cmd):
    words = cmd.replace("xvfb-run -s '-screen 0 1280x1024x24' ", "").split()
    if words[0] == "make":
        assert words[1] in make_targets(), f"README shows `{cmd}` but the Makefile has no target {words[1]}"
    elif words[0] == "rosrun":
        node = WORKSPACE / "src" / words[1] / "nodes" / words[2]
        assert node.is_file() and node.stat().st_mode & 0o111, f"`{cmd}`: {node} is not an executable"
    elif words[0] == "roslaunch":
        arg = words[1]
        path = WORKSPACE / arg if arg.endswith(".launch") else WORKSPACE / "src" / arg / "launch" / words[2]
        assert path.is_file(), f"`{cmd}`: no launch file {path}"
    elif words[:2] == ["python", "-m"]:
        mod = words[2].split(".")
        pkg = WORKSPACE / "src" / mod[0] / "src" / mod[0]
        target = pkg.joinpath(*mod[1:]).with_suffix(".py") if len(mod) > 1 else pkg / "__main__.py"
        assert target.is_file(), f"`{cmd}`: no module {target}"
    elif words[0].startswith(("src/", "tools/")):
        assert (WORKSPACE / words[0]).is_file(), f"`{cmd}`: no file {words[0]}"
    elif words[0] == "source":
        check(cmd.split("&&", 1)[1].strip())
    elif words[0].endswith("bin/python") and not words[1].startswith("-"):
        assert (WORKSPACE / words[1]).is_file(), f"`{cmd}`: no script {words[1]}"


def test_readme_shows_commands():
    cmds = shown_commands()
    kinds = {c.split()[0] for c in cmds}
    assert {"make", "rosrun", "roslaunch"} <= kinds, cmds


@pytest.mark.parametrize("cmd", shown_commands())
def test_every_readme_command_exists(cmd):
    check(cmd)


def test_readme_has_no_unfilled_placeholders():
    assert not re.search(r"\b[A-Z]+_TABLE\b", README)


def test_demo_fast_variant_end_to_end(tmp_path):
    """`make demo`'s own script on the first 3 goals: the three seeds of both shipped stage-3 algorithms on two
    lockstep simulators side by side, and the grouped report."""
    out = tmp_path / "demo"
    res = subprocess.run([sys.executable, str(WORKSPACE / "tools" / "demo.py"), "--goals", "3", "--no-window",
                          "--out", str(out)], capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    for algo in ("d2qn", "d3qn"):
        for seed in (0, 1, 2):
            label = f"{algo}_s{seed}"
            run = out / "runs" / label
            lines = (run / "episodes.txt").read_text().splitlines()
            assert len(lines) == 4 and all(len(l.split()) == 6 for l in lines[1:])
            meta = json.loads((run / "run.json").read_text())
            assert meta["stage"] == 3 and meta["label"] == label and meta["finished"]
            assert meta["obstacles"] == [f"obstacle_{i}" for i in range(1, 5)]
            assert (run / "0.txt").exists()
    report = out / "report"
    md = (report / "summary.md").read_text()
    assert "d2qn" in md and "d3qn" in md
    for name in ("summary.csv", "paths.png", "distributions.png"):
        assert (report / name).stat().st_size > 0
    assert res.stdout.count("summary: 3 episodes") == 6 and "no display" in res.stdout
    assert "run took" in res.stdout and "of wall time" in res.stdout
    for home in ("ros_home_0", "ros_home_1"):
        assert not list((out / home).glob("**/*.pid"))


def test_demo_refuses_a_folder_it_did_not_make(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    res = subprocess.run([sys.executable, str(WORKSPACE / "tools" / "demo.py"), "--goals", "1", "--no-window",
                          "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert res.returncode != 0 and "was not made by `make demo`; nothing was touched" in res.stderr
    assert [p.name for p in out.iterdir()] == ["notes.txt"] and (out / "notes.txt").read_text() == "my notes"
