"""evaluate_batch: models driven together in one process write, byte for byte, the run folders `evaluate` writes for
each model alone; an interrupted batch keeps valid folders and resumes to the same bytes; a bad model is refused
by name before any folder is written. The real simulator, the shipped models, real signals."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tb3_sim_bullet.harness import WORKSPACE
from turtlebot3_dqn.runs import batch_eval
from turtlebot3_dqn.runs import inprocess_run as evaluate
from turtlebot3_dqn.runs.prepare import RunSetupError

SHIPPED = WORKSPACE / "src" / "turtlebot3_dqn" / "save_model"
MODELS = [SHIPPED / f"stage_3_{name}.pt" for name in ("d2qn", "d3qn", "d3qn_s1")]
GOALS = [l for l in (WORKSPACE / "goals.txt").read_text().splitlines() if l.strip() and not l.startswith("#")]
# run.json's wall-clock fields, and the command line (evaluate_batch's, not evaluate's); everything else is compared
WALL_CLOCK = ("started", "finished")
NOT_COMPARED = WALL_CLOCK + ("command",)


def goals_file(tmp_path, n):
    path = tmp_path / f"goals_{n}.txt"
    path.write_text(f"# first {n} goals of goals.txt\n" + "\n".join(GOALS[:n]) + "\n")
    return path


def batch_cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "turtlebot3_dqn.evaluate_batch", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def folder_files(path, skip=NOT_COMPARED):
    """{name: bytes} of every file of a run folder; run.json as its fields without `skip`."""
    out = {}
    for p in sorted(Path(path).iterdir()):
        if p.name == "run.json":
            meta = json.loads(p.read_text())
            out[p.name] = {k: v for k, v in meta.items() if k not in skip}
        else:
            out[p.name] = p.read_bytes()
    return out


@pytest.mark.parametrize("reset_each_episode", [False, True])
def test_a_batch_writes_what_each_model_writes_alone(tmp_path, reset_each_episode):
    goals = goals_file(tmp_path, 8)
    flags = ["--reset-each-episode"] if reset_each_episode else []
    res = batch_cli("--models", *MODELS, "--out-root", tmp_path / "batch", "--goals", goals, "--quiet", *flags)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    for model in MODELS:
        label = model.stem
        opts = {"model": str(model), "out": str(tmp_path / "alone" / label), "goals": str(goals), "label": label,
                "reset_each_episode": reset_each_episode}
        assert evaluate.run(opts, log=lambda m: None) == 0
        alone, batch = folder_files(tmp_path / "alone" / label), folder_files(tmp_path / "batch" / label)
        assert set(alone) == {"run.json", "episodes.txt"} | {f"{ep}.txt" for ep in range(8)}
        assert batch == alone, label
        meta = json.loads((tmp_path / "batch" / label / "run.json").read_text())
        assert meta["label"] == label and meta["finished"] and meta["goals"]["count"] == 8
        assert meta["settings"]["reset_each_episode"] is reset_each_episode
        assert meta["command"].startswith("python -m turtlebot3_dqn.evaluate_batch --models")
        assert res.stdout.count(f"{label}: summary: 8 episodes") == 1
    # the three models drive differently: the comparison is not of three copies of one run
    assert len({(tmp_path / "batch" / m.stem / "episodes.txt").read_bytes() for m in MODELS}) == 3
    total = res.stdout.strip().splitlines()[-1]
    assert total.startswith("evaluate_batch: 3 of 3 runs ended, 24 episodes") and "s of wall time" in total


def episodes_done(folder):
    path = folder / "episodes.txt"
    return len(path.read_text().splitlines()) - 1 if path.exists() else 0


def test_an_interrupted_batch_keeps_its_episodes_and_resumes_to_the_same_bytes(tmp_path):
    n = 20
    goals = goals_file(tmp_path, n)
    runs = batch_eval.batch_options({"goals": str(goals)}, [str(m) for m in MODELS], tmp_path / "whole")
    assert batch_eval.run_batch(runs, log_for=lambda label: lambda m: None).code == 0
    cut = tmp_path / "cut"
    cmd = [sys.executable, "-m", "turtlebot3_dqn.evaluate_batch", "--models", *map(str, MODELS), "--out-root",
           str(cut), "--goals", str(goals), "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + 120
        while episodes_done(cut / MODELS[0].stem) < 2:
            assert proc.poll() is None and time.monotonic() < deadline, proc.stdout.read()
            time.sleep(0.005)
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, out
    done = {m.stem: episodes_done(cut / m.stem) for m in MODELS}
    assert min(done.values()) < n, f"the batch was not cut midway: {done}"
    for model in MODELS:
        label = model.stem
        folder = cut / label
        assert f"evaluate_batch: stopped by SIGINT after {done[label]} of {n} episodes; they are kept in {folder}" \
            in out
        # what is there is valid: whole lines that are the uninterrupted run's, the finished episodes' step files
        whole = folder_files(tmp_path / "whole" / label)
        assert (folder / "episodes.txt").read_bytes() == b"".join(
            whole["episodes.txt"].splitlines(keepends=True)[:done[label] + 1])
        assert sorted(p.name for p in folder.iterdir()) == sorted(
            ["episodes.txt", "run.json"] + [f"{ep}.txt" for ep in range(done[label])])
        assert json.loads((folder / "run.json").read_text())["finished"] is None
    res = batch_cli("--models", *MODELS, "--out-root", cut, "--goals", goals)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    assert res.stdout.count("resuming: replaying") == sum(1 for d in done.values() if d)
    for model in MODELS:  # a resumed run.json also counts its resumes
        resumed = folder_files(cut / model.stem, NOT_COMPARED + ("resumed",))
        assert resumed == folder_files(tmp_path / "whole" / model.stem, NOT_COMPARED + ("resumed",)), model.stem
        assert json.loads((cut / model.stem / "run.json").read_text())["finished"]


def test_a_bad_model_is_named_before_any_folder_is_written(tmp_path, capsys):
    goals = goals_file(tmp_path, 2)
    not_a_checkpoint = tmp_path / "notes.pt"
    not_a_checkpoint.write_text("not a checkpoint")
    missing = tmp_path / "gone" / "stage_3_d3qn_s9.pt"
    root = tmp_path / "out"
    code = batch_eval.main(["--models", str(MODELS[0]), str(missing), str(not_a_checkpoint), "--out-root", str(root),
                            "--goals", str(goals)])
    err = capsys.readouterr().err
    assert code == 2
    assert f"stage_3_d3qn_s9: checkpoint file {missing} does not exist" in err
    assert "notes" in err and str(not_a_checkpoint) in err
    assert "nothing was run and no run folder written" in err and "stage_3_d2qn" not in err
    assert not root.exists()
    with pytest.raises(RunSetupError, match="stage_3_d2qn given to more than one model"):
        batch_eval.batch_options({}, [str(MODELS[0]), str(MODELS[0])], root)
    with pytest.raises(RunSetupError, match="2 labels for 1 models"):
        batch_eval.batch_options({}, [str(MODELS[0])], root, ["a", "b"])
    with pytest.raises(RunSetupError, match="label 'a/b' is not a folder name"):
        batch_eval.batch_options({}, [str(MODELS[0])], root, ["a/b"])
    assert not root.exists()
