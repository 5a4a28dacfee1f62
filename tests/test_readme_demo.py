"""The docs' promises: every command the README, the docs pages and the package READMEs show exists, every link and
workspace path they name resolves, and the demo's code path runs end to end."""
import importlib.util
import json
import re
import subprocess
import sys

import pytest

from tb3_sim_bullet.harness import WORKSPACE

README = (WORKSPACE / "README.md").read_text()
# The front door, the manual (docs/, with the experiment reports) and the package READMEs (src/*/, src/*/*/).
PAGES = sorted({WORKSPACE / "README.md", *WORKSPACE.glob("docs/**/*.md"), *WORKSPACE.glob("src/*/README.md"),
                *WORKSPACE.glob("src/*/*/README.md")})
MOVED_PAGES = ["docs/train.md", "docs/models.md", "docs/infer.md", "docs/evaluate.md", "docs/tasks.md",
               "docs/experiments.md", "docs/sweeps.md", "docs/speed.md", "docs/data-safety.md",
               "docs/file-formats.md", "docs/ros.md", "docs/design.md", "src/tb3_studies/README.md"]


def rel(page):
    return str(page.relative_to(WORKSPACE))


def commands_in(text):
    blocks = re.findall(r"```sh\n(.*?)```", text, re.S)
    lines = [l.split("#")[0].strip().rstrip("&").strip() for b in blocks for l in b.splitlines()]
    inline = re.findall(r"`((?:make|rosrun|roslaunch|python -m|python (?:bench|tools)/|\.venv/bin/python) [^`]+)`", text)
    return [" ".join(l.split()) for l in lines + inline if l]


def shown_commands():
    return commands_in(README)


def all_commands():
    return sorted({(rel(p), c) for p in PAGES for c in commands_in(p.read_text())})


def make_targets():
    text = (WORKSPACE / "Makefile").read_text()
    return set(re.findall(r"^([a-z][a-z_-]*):", text, re.M))


def check(cmd):
    words = cmd.replace("xvfb-run -s '-screen 0 1280x1024x24' ", "").replace("xvfb-run -a -s '-screen 0 1280x1024x24' ", "").split()
    if words[0] == "make":
        assert words[1] in make_targets(), f"`{cmd}` but the Makefile has no target {words[1]}"
        args = dict(w.split("=", 1) for w in words[2:] if re.match(r"^[A-Z_]+=", w))
        if args.get("NAME", "X") not in ("X", "...") and words[1] == "experiment":
            spec = WORKSPACE / "src" / "tb3_studies" / "experiments" / f"{args['NAME']}.yaml"
            assert spec.is_file(), f"`{cmd}`: no experiment {spec}"
        if "SPEC" in args and words[1] == "sweep" and "..." not in args["SPEC"]:
            assert (WORKSPACE / args["SPEC"]).is_file(), f"`{cmd}`: no sweep spec {args['SPEC']}"
        preset = args.get("PRESET", "")
        if preset and "/" not in preset and preset not in ("NAME",):
            assert (WORKSPACE / "src" / "turtlebot3_dqn" / "presets" / f"{preset}.yaml").is_file(), \
                f"`{cmd}`: no preset {preset}"
    elif words[0] == "rosrun":
        node = WORKSPACE / "src" / words[1] / "nodes" / words[2]
        assert node.is_file() and node.stat().st_mode & 0o111, f"`{cmd}`: {node} is not an executable"
    elif words[0] == "roslaunch":
        words = [w.replace("_N.", "_1.") for w in words]  # stage N: the first stage's file stands for all four
        arg = words[1]
        path = WORKSPACE / arg if arg.endswith(".launch") else WORKSPACE / "src" / arg / "launch" / words[2]
        assert path.is_file(), f"`{cmd}`: no launch file {path}"
    elif words[:2] == ["python", "-m"] or (words[0].endswith("bin/python") and words[1:2] == ["-m"]):
        mod = words[2].split(".")
        if not (WORKSPACE / "src" / mod[0]).is_dir():  # not the workspace's: an installed module (pytest, ...)
            assert importlib.util.find_spec(mod[0]), f"`{cmd}`: no module {mod[0]} in the workspace or the venv"
            return
        pkg = WORKSPACE / "src" / mod[0] / "src" / mod[0]
        target = pkg.joinpath(*mod[1:]).with_suffix(".py") if len(mod) > 1 else pkg / "__main__.py"
        assert target.is_file(), f"`{cmd}`: no module {target}"
    elif words[0].startswith(("src/", "tools/")):
        assert (WORKSPACE / words[0]).is_file(), f"`{cmd}`: no file {words[0]}"
    elif words[0] == "source":
        if "&&" in cmd:
            check(cmd.split("&&", 1)[1].strip())
        else:  # the shell set-up line itself
            assert words[1:] == ["devel/setup.bash"], f"`{cmd}`: only devel/setup.bash (made by make build) is sourced"
    elif words[0] == ".":
        assert words[1:] == [".venv/bin/activate"], f"`{cmd}`: only .venv/bin/activate (made by make setup) is sourced"
    elif (words[0] == "python" or words[0].endswith("bin/python")) and not words[1].startswith("-") \
            and "..." not in words[1]:
        assert (WORKSPACE / words[1]).is_file(), f"`{cmd}`: no script {words[1]}"


def slug(heading):
    """GitHub's anchor of a heading: lower case, punctuation dropped (but - and _), spaces as hyphens."""
    text = re.sub(r"[`*]", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(page):
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)
    seen, out = {}, set()
    for h in re.findall(r"^#{1,6} (.+)$", text, re.M):
        s = slug(h)
        n = seen.get(s, 0)
        seen[s] = n + 1
        out.add(s if n == 0 else f"{s}-{n}")
    return out


def links():
    out = []
    for page in PAGES:
        text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if not re.match(r"^[a-z]+:", target):
                out.append((rel(page), target))
    return sorted(set(out))


# Paths in code spans that name a workspace file; placeholders (<x>, {a,b}, *, _N, ...) are not checked.
PATH_SPAN = re.compile(r"`((?:src|tools|bench|launch|docs|tests)/[^`\s]+)`")
PLACEHOLDER = re.compile(r"[<>{}*]|\.\.|_N\b|_N[_.]|\bN\b|NAME|/$")
GENERATED = ("bench/results/",)  # written by `make bench`, not committed


def named_paths():
    out = []
    for page in PAGES:
        for path in PATH_SPAN.findall(page.read_text()):
            if not PLACEHOLDER.search(path) and not path.startswith(GENERATED):
                out.append((rel(page), path.split("::")[0].rstrip(".,;:)")))
    return sorted(set(out))


def test_readme_shows_commands():
    cmds = shown_commands()
    kinds = {c.split()[0] for c in cmds}
    assert {"make", "rosrun", "roslaunch"} <= kinds, cmds


@pytest.mark.parametrize("page,cmd", all_commands())
def test_every_shown_command_exists(page, cmd):
    check(cmd)


def test_the_moved_pages_are_read():
    names = {rel(p) for p in PAGES}
    assert set(MOVED_PAGES) <= names, set(MOVED_PAGES) - names
    shown = {page for page, _ in all_commands()}
    assert {"docs/train.md", "docs/infer.md", "docs/evaluate.md", "docs/sweeps.md", "docs/experiments.md",
            "src/tb3_studies/README.md"} <= shown, shown


@pytest.mark.parametrize("page,target", links())
def test_every_link_resolves(page, target):
    path, _, anchor = target.partition("#")
    where = (WORKSPACE / page).parent / path if path else WORKSPACE / page
    assert where.exists(), f"{page}: link to {target}: no {where}"
    if anchor and where.suffix == ".md":
        assert anchor in anchors(where), f"{page}: link to {target}: no heading #{anchor} in {where.name}"


@pytest.mark.parametrize("page,path", named_paths())
def test_every_named_path_exists(page, path):
    here = (WORKSPACE / page).parent  # a package README may name its own files relative to itself
    assert (WORKSPACE / path).exists() or (here / path).exists(), f"{page} names `{path}`, which does not exist"


PACKAGES = ("tb3_sim_bullet", "turtlebot3_dqn", "tb3_eval_gui", "tb3_studies")
DOTTED = re.compile(r"\b((?:%s)(?:\.[A-Za-z_][A-Za-z0-9_]*)+)" % "|".join(PACKAGES))


def dotted_names():
    out = []
    for page in PAGES:
        for span in re.findall(r"`([^`]+)`", page.read_text()):
            out += [(rel(page), name) for name in DOTTED.findall(span)]
    return sorted(set(out))


def resolve(name):
    """The module file a dotted name lives in and the attribute path left over, or None when no module matches."""
    parts = name.split(".")
    where = WORKSPACE / "src" / parts[0] / "src" / parts[0]
    rest = parts[1:]
    while rest and (where / rest[0]).is_dir():
        where, rest = where / rest[0], rest[1:]
    if rest and (where / f"{rest[0]}.py").is_file():
        return where / f"{rest[0]}.py", rest[1:]
    return (where / "__init__.py", rest) if (where / "__init__.py").is_file() else None


@pytest.mark.parametrize("page,name", dotted_names())
def test_every_named_module_exists(page, name):
    """`turtlebot3_dqn.runs.selection`, `tb3_sim_bullet.paths.WORKSPACE`: the module, and its top-level name."""
    found = resolve(name)
    assert found, f"{page} names `{name}`: no such module"
    path, attrs = found
    if attrs:
        defined = re.search(rf"^(?:def|class) {attrs[0]}\b|^{attrs[0]}\b.*=|^from .* import .*\b{attrs[0]}\b",
                            path.read_text(), re.M)
        assert defined, f"{page} names `{name}`: {path.name} defines no {attrs[0]}"


def test_no_page_names_a_machine_path():
    for page in PAGES:
        assert "/work/" not in page.read_text(), f"{rel(page)} holds a machine path"


def test_readme_has_no_unfilled_placeholders():
    assert not re.search(r"\b[A-Z]+_TABLE\b", README)


def demo(*args, timeout=900):
    return subprocess.run([sys.executable, str(WORKSPACE / "tools" / "demo.py"), "--no-window", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def shipped_stage_3():
    """(algorithm, seed) of every stage-3 model the demo compares by default, read from the file names here (not by
    the demo's code): the ten-seed study's folder, save_model/stage_3_seeds/, or without it save_model/."""
    found = []
    models = WORKSPACE / "src" / "turtlebot3_dqn" / "save_model"
    if any((models / "stage_3_seeds").glob("stage_3_*.pt")):
        models = models / "stage_3_seeds"
    for path in models.glob("stage_3_*.pt"):
        m = re.fullmatch(r"stage_3_([A-Za-z0-9]+?)(?:_s([1-9][0-9]*))?\.pt", path.name)
        if m:
            found.append((m.group(1), int(m.group(2) or 0)))
    return sorted(found)


def check_demo_runs(out, res, labels, goals):
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    for label in labels:
        run = out / "runs" / label
        lines = (run / "episodes.txt").read_text().splitlines()
        assert len(lines) == goals + 1 and all(len(l.split()) == 6 for l in lines[1:])
        meta = json.loads((run / "run.json").read_text())
        assert meta["stage"] == 3 and meta["label"] == label and meta["finished"]
        assert meta["settings"]["reset_each_episode"] is True
        assert meta["obstacles"] == [f"obstacle_{i}" for i in range(1, 5)]
        assert (run / "0.txt").exists()
        assert res.stdout.count(f"demo: {label}: summary: {goals} episodes") == 1
    assert sorted(p.name for p in (out / "runs").iterdir()) == sorted(labels)
    report = out / "report"
    md = (report / "summary.md").read_text()
    assert "d2qn" in md and "d3qn" in md
    for name in ("summary.csv", "paths.png", "distributions.png"):
        assert (report / name).stat().st_size > 0
    assert "run took" in res.stdout and "no display" in res.stdout
    assert res.stdout.strip().splitlines()[-1].startswith("demo: done in ")
    assert res.stdout.strip().splitlines()[-1].endswith(" s of wall time")


def test_demo_fast_variant_end_to_end(tmp_path):
    """`make demo`'s own script on the first 3 goals: every shipped stage-3 model (all seeds of both algorithms)
    evaluated in process, two batches side by side, and the grouped report."""
    models = shipped_stage_3()
    assert {algo for algo, _ in models} == {"d2qn", "d3qn"} and len(models) >= 6
    out = tmp_path / "demo"
    res = demo("--goals", 3, "--out", out)
    check_demo_runs(out, res, [f"{algo}_s{seed}" for algo, seed in models], 3)
    assert "evaluated in process, 2 batches side by side" in res.stdout
    assert res.stdout.count("demo: batch ") == 2 and not (out / "ros_home_0").exists()


def test_demo_ros_fast_variant_end_to_end(tmp_path):
    """`make demo DEMO_ARGS=--ros` on the first 2 goals, seed 0 of each algorithm: tb3_drl.py on two lockstep
    simulators with masters of their own, stopped at the end; its runs are the in-process demo's, byte for byte."""
    out = tmp_path / "demo"
    res = demo("--ros", "--goals", 2, "--seeds", 0, "--out", out)
    check_demo_runs(out, res, ["d2qn", "d3qn"], 2)
    assert "2 runs of tb3_drl.py on stage 3" in res.stdout and "2 lockstep simulators" in res.stdout
    for home in ("ros_home_0", "ros_home_1"):
        assert not list((out / home).glob("**/*.pid"))
    inproc = tmp_path / "inproc"
    res = demo("--goals", 2, "--seeds", 0, "--out", inproc)
    assert res.returncode == 0, res.stderr[-3000:]
    for label in ("d2qn", "d3qn"):
        ros_files = {p.name: p.read_bytes() for p in sorted((out / "runs" / label).glob("*.txt"))}
        assert ros_files == {p.name: p.read_bytes() for p in sorted((inproc / "runs" / label).glob("*.txt"))}
        assert set(ros_files) == {"episodes.txt", "0.txt", "1.txt"}


def test_demo_finds_every_shipped_seed_by_name(tmp_path):
    import demo as demo_tool
    for name in ("stage_3_d2qn.pt", "stage_3_d2qn_s1.pt", "stage_3_d2qn_s12.pt", "stage_3_d3qn_s3.pt",
                 "stage_3_d3qn_s0.pt", "stage_3_d3qn.json", "stage_3_d3qn_best.pt", "stage_2_d2qn_s4.pt"):
        (tmp_path / name).write_text("")
    # seed 0 is only stage_3_<algo>.pt; _s0, other suffixes, other stages and other files are not models of it
    assert demo_tool.shipped_models(3, tmp_path) == {"d2qn": [0, 1, 12], "d3qn": [3]}
    assert demo_tool.shipped_models(2, tmp_path) == {"d2qn": [4]}
    chosen, missing = demo_tool.select_models(3, "d2qn,d3qn", "0,99")
    assert chosen == {"d2qn": [0, 99], "d3qn": [0, 99]}
    assert missing == [str(demo_tool.model_file(3, algo, 99)) for algo in ("d2qn", "d3qn")]
    assert [len(part) for part in demo_tool.halves(list(range(7)), 2)] == [3, 4]
    assert demo_tool.halves(list(range(4)), 2) == [[0, 1], [2, 3]]


def test_demo_refuses_missing_models_before_touching_its_folder(tmp_path):
    out = tmp_path / "demo"
    res = demo("--goals", 1, "--seeds", "0,99", "--out", out, timeout=120)
    assert res.returncode == 2 and "missing shipped model(s)" in res.stderr and "stage_3_d3qn_s99.pt" in res.stderr
    assert not out.exists()


def test_demo_refuses_a_folder_it_did_not_make(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    res = subprocess.run([sys.executable, str(WORKSPACE / "tools" / "demo.py"), "--goals", "1", "--no-window",
                          "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert res.returncode != 0 and "was not made by `make demo`; nothing was touched" in res.stderr
    assert [p.name for p in out.iterdir()] == ["notes.txt"] and (out / "notes.txt").read_text() == "my notes"
