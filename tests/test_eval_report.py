"""Headless report from two small runs, in-process and as the `tb3_eval_gui --report` command."""
import csv
import os
import subprocess
import sys
from pathlib import Path

os.environ["QT_QPA_PLATFORM"] = "offscreen"

import pytest  # noqa: E402

import evalfixtures as fx  # noqa: E402
from tb3_eval_gui import report  # noqa: E402

NODE = Path(__file__).resolve().parents[1] / "src" / "tb3_eval_gui" / "nodes" / "tb3_eval_gui"


def png_size(path):
    data = Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def test_report_files(tmp_path):
    a, b = fx.two_runs(tmp_path, 12)
    out = tmp_path / "report"
    files = report.write_report(out, [a, b], episodes=[0, 1, 2])
    names = {f.name for f in files}
    assert {"summary.csv", "summary.md", "episodes.csv", "paths.png", "distributions.png", "paired.csv"} <= names
    rows = list(csv.DictReader(open(out / "summary.csv")))
    sr = [(r["group"], float(r["value"])) for r in rows if r["quantity"] == "success_rate"]
    assert sorted(g for g, _ in sr) == ["d2qn", "d3qn"] and all(0 <= v <= 1 for _, v in sr)  # once per model
    keys = [(r["group"], r["run"], r["quantity"]) for r in rows]
    assert len(keys) == len(set(keys))
    pl = [r for r in rows if r["quantity"] == "path_length"]
    assert len(pl) == 2 and all(float(r["ci_low"]) <= float(r["mean"]) <= float(r["ci_high"]) for r in pl)
    md = (out / "summary.md").read_text()
    for text in ("## Statistics per group", "## Paired comparison", "## Practical thresholds", "d3qn vs d2qn",
                 "Wilcoxon", "Path curvature"):
        assert text in md
    assert "d3qn is better" in md  # the straight driver turns less
    w, h = png_size(out / "paths.png")
    assert w >= 3 * 400 and h >= 400
    w, h = png_size(out / "distributions.png")
    assert w >= 1000 and h >= 600
    assert len(list(csv.reader(open(out / "episodes.csv")))) == 1 + 24


def test_parse_episodes():
    assert report.parse_episodes("0,1, 5-7") == [0, 1, 5, 6, 7]
    assert report.parse_episodes(None) is None
    with pytest.raises(ValueError, match="--episodes"):
        report.parse_episodes("a")


def test_report_command_with_bad_input(tmp_path):
    a, b = fx.two_runs(tmp_path, 5)
    g = fx.goals(7)
    c = fx.write_run(tmp_path / "other", "other", goal_list=g[2:7], seed=5)
    (tmp_path / "notarun").mkdir()
    env = dict(os.environ, PYTHONPATH=":".join(p for p in sys.path if p), QT_QPA_PLATFORM="offscreen")
    env["PATH"] = f"{Path(sys.executable).parent}:{env.get('PATH', '')}"
    r = subprocess.run([str(NODE), "--report", str(tmp_path / "rep"), str(a), str(b), str(c),
                        str(tmp_path / "notarun"), "--episodes", "0-1"],
                       capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode == 0, r.stderr
    assert "not a run folder" in r.stderr and "goal sets differ" in r.stderr
    assert (tmp_path / "rep" / "summary.md").exists()
    md = (tmp_path / "rep" / "summary.md").read_text()
    assert "d3qn vs other" in md and "common goals" in md
    r = subprocess.run([str(NODE), "--report", str(tmp_path / "rep2"), str(tmp_path / "notarun")],
                       capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode == 2 and "no run could be opened" in r.stderr


def test_report_seed_level_section(tmp_path):
    """Groups whose runs record training seeds get the seed-level section, rows, table and profile; with 3 seeds a
    group has no bootstrap interval and no verdict; plain runs without seeds get none of it."""
    root = tmp_path / "runs"
    for k in range(5):
        fx.write_run(root / "d3qn" / f"s{k}", "d3qn", 4, seed=10 + k, gain=2.0, weave=0.1, training_seed=k)
        fx.write_run(root / "d2qn" / f"s{k}", "d2qn", 4, seed=20 + k, gain=1.2, weave=0.8, training_seed=k)
    out = tmp_path / "report"
    names = [f.name for f in report.write_report(out, [root / "d3qn", root / "d2qn"], episodes=[0])]
    assert names[-3:] == ["seed_level.csv", "seed_profile.png", "seed_power.png"]
    assert png_size(out / "seed_power.png")[0] >= 600
    md = (out / "summary.md").read_text()
    assert "(pooled per-goal tests)" in md and "these particular trained models" in md
    # summary.md opens with the seed-level answer; the pooled tests follow, labelled as about these models
    lead = md[:md.index("## Runs")]
    assert lead.index("**d3qn vs d2qn, across training seeds** (5 and 5 runs") < lead.index(
        "**About these particular trained models**") < lead.index("**d3qn vs d2qn**: ")
    curvature = next(line for line in lead.splitlines() if line.startswith("- Path curvature: d3qn "))
    assert ": **d3qn better**" in curvature and "[" in curvature and "P(d3qn better)" in curvature
    section = md[md.index("## Seed-level statistics"):md.index("## Practical thresholds")]
    assert "- **d3qn vs d2qn**: " in section and "path curvature: d3qn better" in section  # the straight driver
    assert "stratified bootstrap percentile (10000 resamples, seed 0)" in section
    rows = list(csv.DictReader(open(out / "summary.csv")))
    keys = [(r["group"], r["run"], r["quantity"]) for r in rows]
    assert len(keys) == len(set(keys))
    iqm = {r["group"]: r for r in rows if r["run"] == "seed-level IQM" and r["quantity"] == "success_rate"}
    assert set(iqm) == {"d3qn", "d2qn"} and all(r["n"] == "5" for r in iqm.values())
    assert all(float(r["ci_low"]) <= float(r["value"]) <= float(r["ci_high"]) for r in iqm.values())
    table = {r["quantity"]: r for r in csv.DictReader(open(out / "seed_level.csv"))}
    assert table["Path curvature [rad]"]["verdict"] == "d3qn better"
    assert int(table["Success rate"]["seeds per group to detect the threshold"]) >= 1
    w, h = png_size(out / "seed_profile.png")
    assert w >= 600 and h >= 400

    few = [report.grp.GroupSpec(g, tuple(root / g / f"s{k}" for k in range(3))) for g in ("d3qn", "d2qn")]
    report.write_report(tmp_path / "few", few, episodes=[0])
    table = {r["quantity"]: r for r in csv.DictReader(open(tmp_path / "few" / "seed_level.csv"))}
    assert table["Path curvature [rad]"]["verdict"].startswith("no difference established (3 run(s): too few")
    assert "(no CI" in table["Path curvature [rad]"]["IQM a - b [95% CI]"]
    lead = (tmp_path / "few" / "summary.md").read_text().split("## Runs")[0]
    assert "no intervals: 3 run(s): too few" in lead and "**d3qn better**" not in lead

    a, b = fx.two_runs(tmp_path / "plain", 4)
    names = [f.name for f in report.write_report(tmp_path / "plain_rep", [a, b], episodes=[0])]
    assert "seed_level.csv" not in names and "Seed-level" not in (tmp_path / "plain_rep" / "summary.md").read_text()


def test_a_run_that_fails_gets_its_failures_on_one_map_and_a_clean_one_none(tmp_path):
    """failures.png: one plot per run with a collision or a timeout (where it fails, on the world), none for a run
    that reaches every goal; a report with no failure writes no failures.png."""
    bad = fx.write_line_run(tmp_path / "bad", "d2qn", [1.0, 0.5, 1.2, 0.8], ["goal", "collision", "timeout", "goal"],
                            [10.0] * 4)
    good = fx.write_line_run(tmp_path / "good", "d3qn", [1.0] * 4, ["goal"] * 4, [10.0] * 4)
    from tb3_eval_gui import render
    from tb3_eval_gui.groups import GroupSpec, load_groups
    groups, errors = load_groups([GroupSpec("d2qn", [str(bad)]), GroupSpec("d3qn", [str(good)])])
    assert not errors
    assert [m.label for m in render.failed_runs([m for g in groups for m in g.models])] == ["d2qn run 1"]
    files = report.write_report(tmp_path / "r", [bad, good], episodes=[0])
    assert "failures.png" in {f.name for f in files}
    w, h = png_size(tmp_path / "r" / "failures.png")
    assert (w, h) == (460, 460)  # one plot: only the failing run
    assert "failures.png" in (tmp_path / "r" / "summary.md").read_text()
    files = report.write_report(tmp_path / "clean", [good], episodes=[0])
    assert "failures.png" not in {f.name for f in files} and not (tmp_path / "clean" / "failures.png").exists()
