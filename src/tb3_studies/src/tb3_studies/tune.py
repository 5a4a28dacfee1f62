"""Searching a preset's fields with Ray Tune and ASHA, on the staged budget: screen, re-run, confirm.

    python -m tb3_studies.tune SPEC.yaml [--jobs 2] [--address HOST:PORT | auto] [--out DIR] [--smoke]

The SPEC format is in tune_spec.py (and docs/sweeps.md, "Searching"). The stages:
(a) screen: `samples` points drawn from the space (Tune's BasicVariantGenerator), each a Tune trial that trains
    `seeds.screen` seeds together (tune_point.py: train_multi in one process) and reports, every `report_every`
    episodes, the IQM over its seeds of the validation success of each seed's chosen checkpoint (selection.py's
    rule, as a sweep's trials choose); ASHA (time attribute: the episode) stops the weak points at its rungs;
(b) re-run: the best third of the points (the furthest trained, then the highest last report) trained again to
    `max_episodes` with `seeds.rerun` fresh seeds; the winner has the highest IQM of validation success;
(c) confirm: OUT/<tuned>.yaml (spec field `tuned`, default <preset>_tuned), the winner as a preset extending the
    base one (its header says how it was found), and OUT/confirm.yaml, a sweep of `seeds.confirm` fresh seeds on the
    test goals for every algorithm of the search (the winner's first), whose command is printed: the search itself
    never touches the test goals.
A restarted search (the same spec and out) restores each stage's Tune experiment (Tuner.restore: finished trials are
kept, unfinished and failed ones run again, resuming their folders' training and validation) and skips what is done.
OUT/search.json and OUT/search.md record every point, the kept ones and the winner.
"""
from __future__ import annotations

import sys

from turtlebot3_dqn.guard import ctrl_c_exits_130

with ctrl_c_exits_130("tune", __name__):  # Ctrl-C during torch's import: one line, exit 130
    import argparse
    import json
    import os
    import time
    from dataclasses import replace
    from pathlib import Path

    import yaml

    from tb3_sim_bullet.atomicfile import atomic_write
    from tb3_studies.trial import VALIDATION_SEED, shown
    from tb3_studies.trial_runners import RunnerError, head_port_warning, ray_error_line, start_ray, stop_ray
    from tb3_studies.tune_point import METRIC, TIME_ATTR, point_label, tune_trainable
    from tb3_studies.tune_spec import SpecError, TuneSpec, decode, load_tune_spec
    from turtlebot3_dqn.tasks.goals import format_goals, generate_goals
    from turtlebot3_dqn.tasks.preset import load_task, preset_path, set_field

SEARCH_FORMAT = "tb3-tune-search/1"
SMOKE = {"samples": 2, "seeds": 2, "episodes": 3, "goals": 3}  # --smoke: a pipeline check, minutes not hours


class SearchError(RuntimeError):
    pass


def smoke_spec(spec: TuneSpec) -> TuneSpec:
    """The spec cut to a pipeline check: 2 points x 2 seeds x 3 episodes (a rung every episode, ASHA's grace 1),
    3 validation goals, in `<out>_smoke`."""
    n = SMOKE["seeds"]
    return replace(spec, samples=SMOKE["samples"], seeds={"screen": n, "rerun": n, "confirm": n},
                   max_episodes=SMOKE["episodes"], grace_period=1, report_every=1,
                   validation_goals=SMOKE["goals"], out=spec.out.with_name(spec.out.name + "_smoke"))


def pct(x: float) -> str:
    return f"{100 * x:.1f} %"


# ---- the search folder ------------------------------------------------------------------------------------------
def claim_folder(spec: TuneSpec) -> None:
    """OUT/spec.json records the spec a search folder is for; another spec's folder is refused (SearchError)."""
    out = spec.out
    out.mkdir(parents=True, exist_ok=True)
    path = out / "spec.json"
    identity = spec.identity()
    mine = {"format": SEARCH_FORMAT, "spec": identity, "digest": spec.digest(), "from": shown(spec.path)}
    if path.is_file():
        try:
            theirs = json.loads(path.read_text())
        except ValueError:
            theirs = {}
        if theirs.get("digest") != mine["digest"]:
            old = theirs.get("spec", {})
            changed = sorted(k for k in set(old) | set(identity) if old.get(k) != identity.get(k))
            raise SearchError(f"{out} holds the search of another spec ({theirs.get('from', '?')}; fields that differ: "
                              f"{', '.join(changed) or 'the format'}): give another --out, or delete the folder")
        return
    atomic_write(path, json.dumps(mine, indent=2) + "\n", fsync=False)


def validation_goals_file(spec: TuneSpec) -> Path:
    """OUT/validation_goals.txt: N goals of the base task's respawn sampler, seed 1 (as a sweep's trials draw them)."""
    task = load_task(spec.preset)
    goals = generate_goals(spec.validation_goals, seed=VALIDATION_SEED, task=task)
    text = format_goals(goals, f"{spec.validation_goals} validation goals: the {task.name} respawn sampler, seed "
                               f"{VALIDATION_SEED}")
    path = spec.out / "validation_goals.txt"
    if not path.is_file() or path.read_text() != text:
        atomic_write(path, text, fsync=False)
    return path


# ---- Tune ------------------------------------------------------------------------------------------------------
def settings_of(spec: TuneSpec, stage: str, rungs: list[int], goals: Path) -> dict:
    """What a trial of `stage` needs beside its config (tune_point.tune_trainable)."""
    return {"preset": spec.preset, "fields": [d.field for d in spec.space], "choice_fields": spec.choice_fields,
            "seeds": spec.stage_seeds(stage), "save_every": spec.report_every, "validation_goals": str(goals),
            "rungs": rungs, "root": str(spec.out / stage), "rung_timeout": spec.rung_timeout}


def param_space(spec: TuneSpec) -> dict:
    """Tune's space: the algorithm and the fields; with candidates also the preset (the base one for every drawn
    point: a constant draws no random number)."""
    from ray import tune
    space = {"algorithm": tune.choice(list(spec.algorithms)), **{d.field: d.to_tune() for d in spec.space}}
    return {"preset": spec.preset, **space} if spec.candidates else space


def config_keys(spec: TuneSpec) -> tuple:
    return ("preset",) * bool(spec.candidates) + ("algorithm", *(d.field for d in spec.space))


def label_of(spec: TuneSpec, config: dict) -> str:
    """The point label of a Tune config (its choices as JSON text)."""
    config = decode(config, spec.choice_fields)
    return point_label(config.get("preset", spec.preset), config["algorithm"],
                       tuple((d.field, config[d.field]) for d in spec.space))


def make_callback(log, stage: str, max_episodes: int):
    """A Tune callback printing a line per report and per finished, stopped or failed trial."""
    from ray import tune

    class Lines(tune.Callback):
        def on_trial_result(self, iteration, trials, trial, result, **info):
            seeds = ", ".join(f"{pct(v)}" for v in result.get("seed_success", {}).values())
            log(f"{stage} {trial}: episode {result[TIME_ATTR]}, validation IQM {pct(result[METRIC])} "
                f"(seeds {seeds})")

        def on_trial_complete(self, iteration, trials, trial, **info):
            last = trial.last_result or {}
            done = last.get(TIME_ATTR, 0)
            how = "finished" if done >= max_episodes else f"stopped by ASHA at episode {done}"
            log(f"{stage} {trial}: {how}, validation IQM {pct(last.get(METRIC, 0.0))}")

        def on_trial_error(self, iteration, trials, trial, **info):
            log(f"{stage} {trial}: failed (Tune's error file: {trial.local_path}/error.txt)")

    return Lines()


def run_stage(spec: TuneSpec, stage: str, settings: dict, tune_config, log):
    """One stage as a Tune experiment OUT/tune/<stage>, restored when it is there: (its ResultGrid, restored)."""
    from ray import tune
    trainable = tune.with_resources(tune.with_parameters(tune_trainable, settings=settings), {"cpu": 1})
    storage = spec.out / "tune"
    path = storage / stage
    restored = tune.Tuner.can_restore(str(path))
    if restored:  # its param space, searcher, scheduler and callbacks are the ones it was made with
        log(f"{stage}: restoring the Tune experiment {path}: its finished trials are kept, the others run")
        tuner = tune.Tuner.restore(str(path), trainable, resume_unfinished=True, restart_errored=True)
    else:
        callbacks = [make_callback(log, stage, spec.max_episodes)]
        run_config = tune.RunConfig(name=stage, storage_path=str(storage), verbose=0, callbacks=callbacks)
        tuner = tune.Tuner(trainable, param_space=param_space(spec), tune_config=tune_config, run_config=run_config)
    return tuner.fit(), restored


def trial_name_creator(spec: TuneSpec):
    """<label>_<the trial's number>: the name of a trial, of its Tune folder and of its point folder."""
    return lambda trial: f"{label_of(spec, trial.config)}_{trial.trial_id.rsplit('_', 1)[-1]}"


def points_of(spec: TuneSpec, grid) -> list[dict]:
    """A dict per trial of a ResultGrid: label, config, status, last episode and report, its folder's rungs."""
    out = []
    for r in grid:
        m = r.metrics or {}
        tune_config = {k: r.config[k] for k in config_keys(spec)}
        config = decode(tune_config, spec.choice_fields)
        p = {"label": label_of(spec, tune_config), "config": config, "tune_config": tune_config,
             "trial": m.get("trial_id", ""),
             "folder": m.get("folder", ""), "episodes": m.get(TIME_ATTR, 0), "iqm": m.get(METRIC),
             "mean": m.get("val_mean"), "status": "failed" if r.error else "done"}
        if r.error:
            p["error"] = error_line(r.error)
        rungs = Path(p["folder"]) / "rungs.json" if p["folder"] else None
        if rungs and rungs.is_file():
            p["rungs"] = {e: {"iqm": v["iqm"], "mean": v["mean"]}
                          for e, v in json.loads(rungs.read_text()).get("rungs", {}).items()}
        out.append(p)
    return sorted(out, key=lambda p: p["folder"])


def error_line(error: Exception) -> str:
    """A failed trial's error in one line: a rung's PointFailure message, or the innermost error of Ray's."""
    lines = [line.strip() for line in str(error).splitlines()]
    ours = [line.split("PointFailure: ", 1)[1] for line in lines if "PointFailure: " in line]
    return ours[-1] if ours else ray_error_line(error)


def ranked(points: list[dict]) -> list[dict]:
    """The finished points, best first: the furthest trained (ASHA let it go on), then the highest last IQM, then
    the highest mean; one per configuration."""
    ok = sorted((p for p in points if p["status"] == "done" and p["iqm"] is not None),
                key=lambda p: (-p["episodes"], -p["iqm"], -p["mean"], p["label"]))
    best: dict[str, dict] = {}
    for p in ok:
        best.setdefault(p["label"], p)
    return list(best.values())


def incomplete(spec: TuneSpec, stage: str, expected: int) -> bool:
    """Whether a stage's experiment stopped before every trial ended (Ctrl-C), by the state Tune saved last (a
    ResultGrid of an interrupted run counts its stopped trials as terminated)."""
    from ray.tune import ExperimentAnalysis
    trials = ExperimentAnalysis(str(spec.out / "tune" / stage)).trials
    return len(trials) < expected or any(t.status not in ("TERMINATED", "ERROR") for t in trials)


def screen(spec: TuneSpec, goals: Path, log):
    """(a): the random points under ASHA. Returns (points, the scheduler's record (None when the experiment was
    restored: Tune then runs its own copy of the scheduler))."""
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler
    from ray.tune.search import BasicVariantGenerator
    scheduler = ASHAScheduler(time_attr=TIME_ATTR, max_t=spec.max_episodes, grace_period=spec.grace_period,
                              reduction_factor=spec.reduction_factor)
    candidates = spec.candidate_configs()  # evaluated first, then `samples` drawn points
    config = tune.TuneConfig(metric=METRIC, mode="max", scheduler=scheduler,
                             num_samples=spec.samples + len(candidates),
                             search_alg=BasicVariantGenerator(random_state=spec.search_seed,
                                                              points_to_evaluate=candidates or None),
                             trial_name_creator=trial_name_creator(spec),
                             trial_dirname_creator=trial_name_creator(spec))
    if candidates:
        log("screen: candidates as they are: " + "; ".join(f"{Path(c.preset).stem} ({c.algorithm})"
                                                          for c in spec.candidates))
    log(f"screen: {spec.samples} points x {spec.seeds['screen']} seeds ({seed_range(spec, 'screen')}), "
        f"a report every {spec.report_every} episodes to {spec.max_episodes}; ASHA: grace {spec.grace_period}, "
        f"reduction factor {spec.reduction_factor:g}")
    grid, restored = run_stage(spec, "screen", settings_of(spec, "screen", spec.rungs(), goals), config, log)
    return points_of(spec, grid), None if restored else asha_record(spec, scheduler)


def milestones(spec: TuneSpec) -> list[float]:
    """ASHA's rungs (one bracket): grace_period x reduction_factor^k up to max_episodes."""
    out, m = [], float(spec.grace_period)
    while m <= spec.max_episodes:
        out.append(m)
        m *= spec.reduction_factor
    return out


def asha_record(spec: TuneSpec, scheduler) -> dict:
    """The scheduler, its rungs and, when it is the object this run's Tune used (not a restored one), what it
    recorded at each rung ({milestone: {trial id: IQM}}) and how many trials it stopped."""
    rec: dict = {"scheduler": type(scheduler).__name__, "time_attr": TIME_ATTR, "metric": METRIC,
                 "max_t": spec.max_episodes, "grace_period": spec.grace_period,
                 "reduction_factor": spec.reduction_factor, "milestones": milestones(spec)}
    try:  # its bookkeeping (Ray 2.61's _Bracket): empty when a restored experiment used its own copy
        rec["recorded"] = {f"{m:g}": dict(r) for m, r in sorted(scheduler._brackets[0]._rungs)}
        rec["stop_decisions"] = int(scheduler._num_stopped)  # below a rung's cutoff, or at max_t
    except (AttributeError, IndexError, TypeError):
        pass
    return rec


def rerun(spec: TuneSpec, kept: list[dict], goals: Path, log):
    """(b): the kept points to max_episodes with fresh seeds, no early stopping. Returns their points."""
    from ray import tune
    from ray.tune.search import BasicVariantGenerator
    config = tune.TuneConfig(metric=METRIC, mode="max", num_samples=len(kept),
                             search_alg=BasicVariantGenerator(points_to_evaluate=[p["tune_config"] for p in kept]),
                             trial_name_creator=trial_name_creator(spec),
                             trial_dirname_creator=trial_name_creator(spec))
    log(f"rerun: the best {len(kept)} of {spec.points} points x {spec.seeds['rerun']} fresh seeds "
        f"({seed_range(spec, 'rerun')}) to episode {spec.max_episodes}")
    grid, _restored = run_stage(spec, "rerun", settings_of(spec, "rerun", [spec.max_episodes], goals), config, log)
    return points_of(spec, grid)


def seed_range(spec: TuneSpec, stage: str) -> str:
    s = spec.stage_seeds(stage)
    return f"seed {s[0]}" if len(s) == 1 else f"seeds {s[0]}-{s[-1]}"


# ---- (c): the winner as a preset, and its confirmation --------------------------------------------------------
def tuned_name(spec: TuneSpec) -> str:
    return spec.tuned or f"{Path(spec.preset).stem}_tuned"


def extends_of(preset: str, folder: Path) -> str:
    """How the tuned preset names its base: by name, or a .yaml's path relative to the tuned file's folder."""
    if not preset.endswith((".yaml", ".yml")):
        return preset
    return os.path.relpath(preset_path(preset).resolve(), folder.resolve())


def write_winner(spec: TuneSpec, winner: dict, kept: list[dict], command: str) -> tuple:
    """OUT/<preset>_tuned.yaml and OUT/confirm.yaml (a sweep spec); (their paths, the confirmation command)."""
    out = spec.out
    preset_file = out / f"{tuned_name(spec)}.yaml"
    confirm_file = out / "confirm.yaml"
    confirm = f"python -m tb3_studies.sweep {shown(confirm_file)}"
    algo = winner["config"]["algorithm"]
    fields = {d.field: winner["config"][d.field] for d in spec.space}
    base = winner["config"].get("preset", spec.preset)  # a candidate that won is the base of the tuned preset
    data: dict = {"extends": extends_of(base, out),
                  "description": f"{Path(base).stem} with the fields a search chose (train with --algo {algo})"}
    for k, v in fields.items():
        set_field(data, k, v)
    seeds = ", ".join(f"seed {s} {pct(v['success'])}" for s, v in winner["seeds"].items())
    header = wrap([
        f"{tuned_name(spec)}: {Path(base).stem} with the fields a search chose ({time.strftime('%Y-%m-%d')}, "
        f"spec {shown(spec.path)}), found by",
    ]) + [f"  {command}"] + wrap([
        ("The candidates " + ", ".join(f"{Path(c.preset).stem} ({c.algorithm})" for c in spec.candidates)
         + " as they are, and " if spec.candidates else "")
        + f"{spec.samples} points drawn at random (Ray Tune's BasicVariantGenerator, seed {spec.search_seed}) over "
        f"the algorithms {', '.join(spec.algorithms)} and {', '.join(d.field for d in spec.space)}; each trained "
        f"with {spec.seeds['screen']} seeds ({seed_range(spec, 'screen')}) under ASHA (grace {spec.grace_period}, "
        f"reduction factor {spec.reduction_factor:g}, up to episode {spec.max_episodes}), reported every "
        f"{spec.report_every} episodes as the IQM over its seeds of the validation success of each seed's chosen "
        f"checkpoint; the best {len(kept)} re-run with {spec.seeds['rerun']} fresh seeds "
        f"({seed_range(spec, 'rerun')}) to episode {spec.max_episodes}.",
        f"Winner: {algo}, validation success IQM {pct(winner['iqm'])} ({seeds}; {spec.validation_goals} goals of the "
        f"{Path(spec.preset).stem} respawn sampler, seed {VALIDATION_SEED}; the test goals were never used to "
        f"choose). Train it with --algo {algo} (the search trained with train_multi's fast update, the "
        f"confirmation with train.py's).",
        f"Confirm it with {spec.seeds['confirm']} fresh seeds ({seed_range(spec, 'confirm')}) on the test goals:",
    ]) + [f"  {confirm}"]
    text = "".join(f"# {line}\n" for line in header) + yaml.safe_dump(data, sort_keys=False, default_flow_style=None)
    atomic_write(preset_file, text, fsync=False)
    load_task(str(preset_file))  # it resolves and validates (a TaskError here is a bug)
    # every algorithm of the search, the winner's first: the targets are per stage and algorithm
    algorithms = [algo] + [a for a in spec.algorithms if a != algo]
    sweep = {"name": f"{tuned_name(spec)}_confirm", "presets": [shown(preset_file)], "algorithms": algorithms,
             "seeds": spec.stage_seeds("confirm"), "episodes": spec.max_episodes, "save_every": spec.report_every,
             "select": "validation", "validation_goals": shown(out / "validation_goals.txt"), "test_goals": None,
             "out": shown(out / "confirm"), "trial_timeout_minutes": 720, "chained_test": True,
             **({"extra_test_goals": [shown(Path(g)) for g in spec.extra_test_goals]} if spec.extra_test_goals else {})}
    confirm_header = wrap([
        f"The confirmation of {shown(preset_file)}, written by the search `{command}`: {' and '.join(algorithms)} with "
        f"{spec.seeds['confirm']} seeds the search never used, each chosen on the search's validation goals and "
        f"tested on the task's test goals, each from the spawn point and chained (each from where the last one "
        f"ended). Run:"]) + [f"  {confirm}"]
    atomic_write(confirm_file, "".join(f"# {line}\n" for line in confirm_header)
                 + yaml.safe_dump(sweep, sort_keys=False, default_flow_style=None), fsync=False)
    return preset_file, confirm_file, confirm


def wrap(lines: list[str], width: int = 116) -> list[str]:
    """Header lines wrapped at `width` characters (a command is never split)."""
    out = []
    for line in lines:
        cur = ""
        for word in line.split(" "):
            if cur and len(cur) + 1 + len(word) > width:
                out.append(cur)
                cur = word
            else:
                cur = f"{cur} {word}" if cur else word
        out.append(cur)
    return out


def write_record(spec: TuneSpec, record: dict) -> Path:
    """OUT/search.json and OUT/search.md (a table per stage)."""
    atomic_write(spec.out / "search.json", json.dumps(record, indent=2, default=str) + "\n", fsync=False)
    lines = [f"# Search {spec.name}", "", f"From `{shown(spec.path)}`; `{record['command']}`.", ""]
    keys = list(config_keys(spec))  # with candidates, the preset first
    for stage in ("screen", "rerun"):
        points = record.get(stage) or []
        if not points:
            continue
        lines += [f"## {stage}", "", "| point | status | episodes | validation IQM | mean | " + " | ".join(keys)
                  + " |", "|---" * (5 + len(keys)) + "|"]
        for p in points:
            iqm = "-" if p["iqm"] is None else pct(p["iqm"])
            mean = "-" if p["mean"] is None else pct(p["mean"])
            values = [str(p["config"][k]) for k in keys]
            lines.append(f"| {p['label']} | {p['status']} | {p['episodes']} | {iqm} | {mean} | "
                         + " | ".join(values) + " |")
        lines.append("")
    screened = [p for p in record.get("screen") or [] if p["status"] == "done" and p["iqm"] is not None]
    if screened:
        from tb3_studies.tune_report import draw, sensitivity, table_lines
        lines += ["## Sensitivity", "", *table_lines(sensitivity(spec, screened)), ""]
        try:
            png = draw(spec, screened, spec.out / "sensitivity.png")
            lines += [f"![validation success of the screened points against each field]({png.name})", ""]
        except OSError as e:  # the tables above are written whatever becomes of the figure
            lines += [f"(the figure could not be drawn: {e})", ""]
    if record.get("winner"):
        w = record["winner"]
        lines += ["## Winner", "", f"{w['label']} ({w['config']['algorithm']}): validation IQM {pct(w['iqm'])}; "
                  f"preset `{w['preset']}`; confirm with `{w['confirm']}`.", ""]
    path = spec.out / "search.md"
    atomic_write(path, "\n".join(lines), fsync=False)
    return path


def winner_of(spec: TuneSpec, rerun_points: list[dict]) -> dict:
    """The re-run point with the highest IQM of validation success (then mean, then label), with its seeds."""
    best = min((p for p in rerun_points if p["status"] == "done" and p["iqm"] is not None),
               key=lambda p: (-p["iqm"], -p["mean"], p["label"]))
    rungs = json.loads((Path(best["folder"]) / "rungs.json").read_text())["rungs"]
    return dict(best, seeds=rungs[str(spec.max_episodes)]["seeds"])


def earlier_record(spec: TuneSpec) -> dict:
    """OUT/search.json of an earlier run of the search ({} when there is none)."""
    try:
        return json.loads((spec.out / "search.json").read_text())
    except (OSError, ValueError):
        return {}


# ---- the command ----------------------------------------------------------------------------------------------
def search(spec: TuneSpec, jobs: int, address: str | None, command: str, log=print) -> int:
    claim_folder(spec)
    goals = validation_goals_file(spec)
    os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "0")  # Tune's classic reporter, silent at verbose 0: our lines only
    ray, capacity, where, scratch = start_ray(jobs, address, spec.out, log)
    record: dict = {"format": SEARCH_FORMAT, "spec": shown(spec.path), "command": command, "where": where}
    try:
        log(f"search {spec.name}: base preset {spec.preset}, on {where}; out {spec.out}")
        screened, asha = screen(spec, goals, log)
        record.update(screen=screened, asha=asha or earlier_record(spec).get("asha"))
        if incomplete(spec, "screen", spec.points):
            write_record(spec, record)
            log("interrupted: run the same command again to resume the search")
            return 130
        failed = [p for p in screened if p["status"] == "failed"]
        if failed:
            write_record(spec, record)
            for p in failed:
                log(f"screen {p['label']}: failed: {p.get('error', '')}")
            log(f"{len(failed)} of {len(screened)} points failed; the re-run waits for every point: fix the cause and "
                f"run the same command again (the failed points run again, the others are kept)")
            return 1
        kept = ranked(screened)[:spec.kept]
        record["kept"] = [p["label"] for p in kept]
        log("kept: " + "; ".join(f"{p['label']} (episode {p['episodes']}, IQM {pct(p['iqm'])})" for p in kept))
        rerun_points = rerun(spec, kept, goals, log)
        record["rerun"] = rerun_points
        if incomplete(spec, "rerun", len(kept)):
            write_record(spec, record)
            log("interrupted: run the same command again to resume the search")
            return 130
        if any(p["status"] == "failed" for p in rerun_points):
            write_record(spec, record)
            log("a re-run point failed: fix the cause and run the same command again")
            return 1
        winner = winner_of(spec, rerun_points)
        preset_file, confirm_file, confirm = write_winner(spec, winner, kept, command)
        record["winner"] = dict(winner, preset=shown(preset_file), confirm=confirm)
        report = write_record(spec, record)
        log(f"winner: {winner['label']} ({winner['config']['algorithm']}), validation IQM {pct(winner['iqm'])} over "
            f"{seed_range(spec, 'rerun')}")
        log(f"preset: {preset_file}")
        log(f"report: {report}")
        log(f"confirm ({spec.seeds['confirm']} fresh seeds x {spec.max_episodes} episodes on the test goals): "
            f"{confirm}")
        return 0
    finally:
        stop_ray(ray, scratch)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tb3_studies.tune", description=__doc__.split("\n\n")[0])
    ap.add_argument("spec", help="the search's SPEC.yaml")
    ap.add_argument("--jobs", type=int, default=2, help="trials side by side on a local Ray (default 2: one per core)")
    ap.add_argument("--address", help="join a running Ray cluster (HOST:PORT, or auto) instead of starting one")
    ap.add_argument("--out", help="output folder (default: the spec's out)")
    ap.add_argument("--smoke", action="store_true",
                    help=f"a pipeline check: {SMOKE['samples']} points x {SMOKE['seeds']} seeds x {SMOKE['episodes']} "
                         f"episodes, {SMOKE['goals']} validation goals, in <out>_smoke")
    a = ap.parse_args(argv)
    try:
        spec = load_tune_spec(a.spec)
    except SpecError as e:
        print(f"tune: {e}", file=sys.stderr)
        return 2
    if a.jobs < 1:
        print("tune: --jobs must be >= 1", file=sys.stderr)
        return 2
    if a.smoke:
        spec = smoke_spec(spec)
    if a.out:
        spec = replace(spec, out=Path(a.out).resolve())
    if a.address and (warning := head_port_warning(a.address)):
        print(f"tune: warning: {warning}", file=sys.stderr)
    command = "python -m tb3_studies.tune " + " ".join(sys.argv[1:] if argv is None else list(argv))
    log = lambda m: print(m, flush=True)  # noqa: E731
    try:
        return search(spec, a.jobs, a.address, command, log)
    except (SearchError, RunnerError) as e:
        print(f"tune: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    with ctrl_c_exits_130("tune", __name__):
        sys.exit(main())
