#!/usr/bin/env python3
"""`make demo`: compare D2QN and D3QN on stage 3 over goals.txt, every shipped training seed of each, end to end.

Evaluates every shipped stage-3 model (save_model/stage_3_<algo>.pt is seed 0, stage_3_<algo>_s<k>.pt seed k; any
number of seeds per algorithm) with every goal driven from the spawn point (so that a goal is the same drive for
every model and the per-goal comparison pairs like with like; `--continue-from-goal` for [DQN-eval]'s protocol),
writes the grouped report (the algorithms compared across seeds) and opens the comparison window when a display is
available. By default the models are evaluated in process (`evaluate_batch`: the models driven together, each with
its own simulator and run folder, in one process per core, half the models each); its run folders are the ones
`tb3_drl.py` writes in lockstep (the tests compare the two). `--ros` runs `tb3_drl.py` over ROS instead: ROS
masters of its own on free ports (never a user's), one stage-3 simulator in lockstep per lane (two lanes, one per
core), stopped at the end. `--goals N` uses the first N goals (the tests' fast variant). The output folder is the
demo's own: it refuses a folder it did not make, and replaces only the runs, report and goals it wrote there before.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from tb3_sim_bullet.harness import WORKSPACE, RosMaster, node_output, start_simulator, start_node, stop_process

MODELS = WORKSPACE / "src" / "turtlebot3_dqn" / "save_model"
SEED_MODELS = MODELS / "stage_3_seeds"  # the ten-seed stage-3 study (tools/seed_study.py); the same names
MARKER = ".made_by_make_demo"
OWNED = ("runs", "report", "goals.txt", "ros_home_0", "ros_home_1")


def model_file(stage: int, algo: str, seed: int, folder: Path | None = None) -> Path:
    return (folder or MODELS) / (f"stage_{stage}_{algo}.pt" if seed == 0 else f"stage_{stage}_{algo}_s{seed}.pt")


def shipped_models(stage: int, folder: Path | None = None) -> dict[str, list[int]]:
    """{algorithm: its seeds, ascending} of the models in `folder` (default: the shipped ones) for a stage:
    stage_<stage>_<algo>.pt is seed 0, stage_<stage>_<algo>_s<k>.pt seed k."""
    folder = folder or MODELS
    name = re.compile(rf"stage_{stage}_([A-Za-z0-9]+)(?:_s(\d+))?\.pt")
    found: dict[str, set[int]] = {}
    for path in sorted(folder.glob(f"stage_{stage}_*.pt")):
        m = name.fullmatch(path.name)
        if m and path.name == model_file(stage, m.group(1), int(m.group(2) or 0)).name:  # _s0 is not seed 0's name
            found.setdefault(m.group(1), set()).add(int(m.group(2) or 0))
    return {algo: sorted(seeds) for algo, seeds in sorted(found.items())}


def prepare_out(out: Path) -> None:
    """Make `out` the demo's folder, or refuse: never delete what the demo did not write."""
    if out.exists() and any(out.iterdir()) and not (out / MARKER).exists():
        raise SystemExit(f"demo: {out} exists and was not made by `make demo`; nothing was touched. "
                         f"Give another folder (DEMO_ARGS='--out DIR') or empty it yourself.")
    out.mkdir(parents=True, exist_ok=True)
    (out / MARKER).write_text("this folder is rewritten by `make demo` (runs/, report/, goals.txt)\n")
    for name in OWNED:
        p = out / name
        if p.is_dir():
            shutil.rmtree(p)
        elif p.exists():
            p.unlink()


def run_model(cmd, master, log, timeout):
    proc = start_node(cmd, master, log_name=log)
    try:
        proc.wait(timeout)
    except subprocess.TimeoutExpired:
        stop_process(proc)
        raise RuntimeError(f"{' '.join(cmd)} did not finish within {timeout} s; log: {proc.log_path}")
    out = node_output(proc)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{out[-3000:]}")
    return out


def lane(index, jobs, stage, goals, out, lines, errors, extra):
    """One master + one lockstep simulator; runs its models one after the other."""
    master = RosMaster(home=str(out / f"ros_home_{index}")).start()
    sim = None
    try:
        sim = start_simulator(master, stage, launch=True)
        for label, model in jobs:
            run_dir = out / "runs" / label
            t0 = time.monotonic()
            log = run_model(["rosrun", "turtlebot3_dqn", "tb3_drl.py", f"_model:={model}", f"_out:={run_dir}",
                             f"_goals:={goals}", f"_label:={label}"] + extra, master, f"tb3_drl_{label}", timeout=900)
            summary = [l for l in log.splitlines() if l.startswith("summary:")]
            lines.append(f"demo: {label}: {summary[-1] if summary else '(no summary)'} "
                         f"(run took {time.monotonic() - t0:.1f} s of wall time)")
            print(lines[-1], flush=True)
    except BaseException as e:  # reported by the main thread
        errors.append(e)
    finally:
        if sim is not None:
            stop_process(sim)
        master.stop()


def default_models_dir(stage: int) -> Path:
    """The ten-seed study's folder when it holds models of the stage, else save_model/ (the three-seed set)."""
    return SEED_MODELS if SEED_MODELS.is_dir() and shipped_models(stage, SEED_MODELS) else MODELS


def select_models(stage: int, algos_arg: str, seeds_arg: str, folder: Path | None = None
                  ) -> tuple[dict[str, list[int]], list[str]]:
    """({algorithm: seeds} to compare, the model files missing): the algorithms and seeds asked for, by default
    every shipped one (`shipped_models`) of `folder` (default save_model/)."""
    folder = folder or MODELS
    found = shipped_models(stage, folder)
    algos = [m for m in algos_arg.split(",") if m] or list(found)
    seeds = [int(s) for s in seeds_arg.split(",") if s]
    chosen = {algo: seeds or found.get(algo, [0]) for algo in algos}
    missing = [str(model_file(stage, algo, seed, folder)) for algo, ss in chosen.items() for seed in ss
               if not model_file(stage, algo, seed, folder).exists()]
    return chosen, missing


def halves(jobs, n):
    """`jobs` cut into `n` consecutive parts of (nearly) equal size."""
    return [jobs[i * len(jobs) // n:(i + 1) * len(jobs) // n] for i in range(n)]


def batch_lanes(jobs, n, goals, out, lines, continue_from_goal, timeout=900) -> None:
    """`evaluate_batch` in `n` processes side by side (`halves(jobs, n)`: each its share of the models), the run
    folders under out/runs; each model's summary line printed as it comes. RuntimeError naming the batch when one
    fails; on any exit the batches still running are stopped as Ctrl-C stops them (finished episodes kept)."""
    procs, readers, logs = [], [], []
    for i, part in enumerate(halves(jobs, n)):
        cmd = ([sys.executable, "-m", "turtlebot3_dqn.evaluate_batch", "--models"] + [str(m) for _l, m in part]
               + ["--labels"] + [label for label, _m in part]
               + ["--out-root", str(out / "runs"), "--goals", str(goals), "--quiet"]
               + ([] if continue_from_goal else ["--reset-each-episode"]))
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        procs.append((cmd, proc))
        logs.append([])
        labels = {label for label, _m in part}
        readers.append(threading.Thread(target=echo_summaries, args=(proc, labels, logs[-1], lines, i, n)))
        readers[-1].start()
    try:
        deadline = time.monotonic() + timeout
        for cmd, proc in procs:
            try:
                proc.wait(max(1.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                raise RuntimeError(f"{' '.join(cmd)} did not finish within {timeout} s") from None
    finally:
        for _cmd, proc in procs:
            stop_batch(proc)
        for t in readers:
            t.join()
    for (cmd, proc), log in zip(procs, logs):
        if proc.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}):\n" + "".join(log)[-3000:])


def stop_batch(proc) -> None:
    """Stop a batch that still runs as Ctrl-C does (its finished episodes kept), once: a batch that got the same
    Ctrl-C as the demo is given a moment to end on its own, as a second signal could tear its closing."""
    for signum in (None, signal.SIGINT, signal.SIGKILL):
        if proc.poll() is not None:
            return
        if signum is not None:
            proc.send_signal(signum)
        try:
            proc.wait(5 if signum is None else 60)
        except subprocess.TimeoutExpired:
            pass


def echo_summaries(proc, labels, log, lines, index, n) -> None:
    """Read a batch's output; print each model's summary (and the batch's total) as a demo line."""
    for text in proc.stdout:
        log.append(text)
        label, _, rest = text.rstrip("\n").partition(": ")
        if label in labels and rest.startswith("summary:"):
            lines.append(f"demo: {label}: {rest}")
            print(lines[-1], flush=True)
        elif label == "evaluate_batch":
            print(f"demo: batch {index + 1} of {n}: {rest}", flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(WORKSPACE / "demo_out"), help="where runs and report go")
    ap.add_argument("--goals", type=int, default=0, help="use only the first N goals of goals.txt")
    ap.add_argument("--stage", type=int, default=3)
    ap.add_argument("--models", default="", help="algorithms to compare, e.g. d2qn,d3qn (default: every one "
                                                 "shipped for the stage)")
    ap.add_argument("--seeds", default="", help="training seeds of each algorithm, e.g. 0,1,2 (default: every "
                                                "one shipped)")
    ap.add_argument("--lanes", type=int, default=2, help="processes (in process) or simulators (--ros) run side "
                                                         "by side (one per core)")
    ap.add_argument("--ros", action="store_true",
                    help="run tb3_drl.py over ROS (masters and lockstep simulators of its own) instead of the "
                         "in-process batches")
    ap.add_argument("--continue-from-goal", action="store_true",
                    help="start each goal where the last episode ended ([DQN-eval]'s protocol) instead of from the "
                         "spawn point; the per-goal comparison then pairs drives from different start points")
    ap.add_argument("--no-window", action="store_true")
    ap.add_argument("--models-dir", type=Path, default=None,
                    help="where the models are (default: save_model/stage_3_seeds/, the ten-seed study, when it "
                         "holds models of the stage, else save_model/, the three-seed set)")
    a = ap.parse_args(argv)
    t_start = time.monotonic()
    models_dir = a.models_dir or default_models_dir(a.stage)
    chosen, missing = select_models(a.stage, a.models, a.seeds, models_dir)
    if missing or not chosen:
        print(f"demo: missing shipped model(s): {', '.join(missing) or f'none for stage {a.stage}'} (train them "
              f"with `make train STAGE={a.stage} ALGO=... SEED=...` and ship them with tools/ship_models.py)",
              file=sys.stderr)
        return 2
    out = Path(a.out).resolve()
    prepare_out(out)
    goals = WORKSPACE / "goals.txt"
    if a.goals:
        lines = [l for l in goals.read_text().splitlines() if l.strip() and not l.startswith("#")][: a.goals]
        goals = out / "goals.txt"
        goals.write_text(f"# first {a.goals} goals of goals.txt\n" + "\n".join(lines) + "\n")

    algos = list(chosen)
    one_seed = all(len(seeds) == 1 for seeds in chosen.values())
    label = (lambda algo, seed: algo if one_seed else f"{algo}_s{seed}")
    # seed by seed, the algorithms side by side: consecutive halves hold both algorithms
    jobs = [(label(algo, seed), model_file(a.stage, algo, seed, models_dir))
            for seed, algo in sorted((seed, algo) for algo, seeds in chosen.items() for seed in seeds)]
    n = max(1, min(a.lanes, len(jobs)))
    seeds_text = ", ".join(f"{algo} seeds {','.join(map(str, seeds))}" for algo, seeds in chosen.items())
    protocol = ("each goal from where the last ended" if a.continue_from_goal else
                "each goal from the spawn point (the same drive for every model, so goals pair exactly)")
    results: list[str] = []
    if a.ros:
        print(f"demo: {len(jobs)} runs of tb3_drl.py on stage {a.stage} ({seeds_text}), {n} lockstep simulators "
              f"side by side, masters of their own; {protocol}")
        extra = [] if a.continue_from_goal else ["_reset_each_episode:=true"]
        errors: list[BaseException] = []
        threads = [threading.Thread(target=lane, args=(i, jobs[i::n], a.stage, goals, out, results, errors, extra))
                   for i in range(n)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        if errors:
            print(f"demo: {errors[0]}", file=sys.stderr)
            return 1
    else:
        print(f"demo: {len(jobs)} models on stage {a.stage} ({seeds_text}) evaluated in process, {n} batches side "
              f"by side (evaluate_batch: each model its own simulator, in lockstep); {protocol}")
        try:
            batch_lanes(jobs, n, goals, out, results, a.continue_from_goal)
        except RuntimeError as e:
            print(f"demo: {e}", file=sys.stderr)
            return 1
        except KeyboardInterrupt:
            print(f"demo: stopped; the finished episodes are in {out / 'runs'} (the next `make demo` starts over)",
                  file=sys.stderr)
            return 130
    report = out / "report"
    groups = [f"{algo}=" + ",".join(str(out / "runs" / label(algo, seed)) for seed in chosen[algo]) for algo in algos]
    cmd = [sys.executable, "-m", "tb3_eval_gui", "--report", str(report)] + groups
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300,
                         env=dict(os.environ, QT_QPA_PLATFORM="offscreen"))
    if res.returncode != 0:
        print(res.stdout + res.stderr, file=sys.stderr)
        return res.returncode
    print(f"demo: report in {report} (summary.md, summary.csv, PNGs); runs in {out / 'runs'}")
    md = report / "summary.md"
    if md.exists():
        head = [l for l in md.read_text().splitlines() if l.strip()][:16]
        print("\n".join(head))
    viewer = f"rosrun tb3_eval_gui tb3_eval_gui {' '.join(groups)}"
    if os.environ.get("DISPLAY") and not a.no_window:
        print("demo: opening the comparison window (close it to finish)")
        subprocess.run([sys.executable, "-m", "tb3_eval_gui"] + groups)
    else:
        print(f"demo: no display; open the comparison window with:\n  {viewer}\n"
              f"or under a virtual display:\n  xvfb-run -s '-screen 0 1280x1024x24' {viewer}")
    print(f"demo: done in {time.monotonic() - t_start:.1f} s of wall time")
    return 0


if __name__ == "__main__":
    sys.exit(main())
