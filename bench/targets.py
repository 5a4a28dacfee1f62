"""The targets `make bench` judges its figures by: one PASS or FAIL line per target, from bench/results/all.json.

A target is either relative (a ratio measured side by side in one run, or a real-time factor the simulator must
hold: it does not depend on the machine's speed as long as the machine keeps up) or "machine-dependent" (an
absolute rate on this machine; all.json records its core count and CPU model beside the verdicts)."""
from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Callable

RELATIVE, MACHINE = "relative", "machine-dependent"


@dataclass(frozen=True)
class Target:
    name: str
    kind: str            # RELATIVE or MACHINE
    figure: Callable     # benchmarks dict -> number (KeyError / TypeError: the figure is missing)
    test: Callable       # number -> bool
    wanted: str          # the target in words, e.g. ">= 5,000"
    unit: str = ""


def _core(stage):
    return lambda b: b["bench_sim"]["core"][stage]["periods_per_s"]


def _drl(stage):
    return lambda b: next(r for r in b["bench_drl"]["tb3_drl_99_goals"] if r["stage"] == stage)["wall_seconds"]


TARGETS = [
    *[Target(f"simulator core, control periods per wall second, {s}", MACHINE, _core(s), lambda v: v >= 5000,
             ">= 5,000", "/s") for s in ("stage_1", "stage_2", "stage_3", "stage_4")],
    Target("ROS lockstep round trips per second (client on /scan and /odom)", MACHINE,
           lambda b: b["bench_sim"]["lockstep"]["odom"]["round_trips_per_s"], lambda v: v >= 1000, ">= 1,000", "/s"),
    Target("ROS lockstep round trips per second (use_sim_time client)", MACHINE,
           lambda b: b["bench_sim"]["lockstep"]["simtime"]["round_trips_per_s"], lambda v: v >= 1000, ">= 1,000",
           "/s"),
    Target("real-time mode holds real_time_factor 1", RELATIVE,
           lambda b: b["bench_sim"]["real_time"]["rtf_1"]["real_time_factor"], lambda v: abs(v - 1) <= 0.05,
           "1 +- 5 %"),
    Target("real-time mode holds real_time_factor 10", RELATIVE,
           lambda b: b["bench_sim"]["real_time"]["rtf_10"]["real_time_factor"], lambda v: abs(v - 10) <= 0.5,
           "10 +- 5 %"),
    *[Target(f"minibatch targets, batched vs the reference's per-sample loop ({a})", RELATIVE,
             (lambda a: lambda b: b["bench_dqn"][f"update_ratio_{a}"]["targets"]["ratio"])(a), lambda v: v >= 20,
             ">= 20x", "x") for a in ("dqn", "d3qn")],
    *[Target(f"tb3_drl.py, 99 goals in lockstep, wall seconds incl. process start (stage {s})", MACHINE, _drl(s),
             lambda v: v <= 30, "<= 30 s", " s") for s in (1, 3)],
    Target("in-process training, env steps/s: train --fast vs the default loop (stage-1 D3QN, side by side)",
           RELATIVE, lambda b: b["bench_train_throughput"]["ratio_fast_over_default"], lambda v: v >= 3, ">= 3x",
           "x"),
    Target("in-process training, aggregate env steps/s: train_multi K=4 vs 4 default processes 2 at a time",
           RELATIVE, lambda b: b["bench_train_throughput"]["ratio_multi_over_separate"], lambda v: v >= 2, ">= 2x",
           "x"),
    Target("evaluation: open two 99-episode runs and draw the first episode, seconds", MACHINE,
           lambda b: b["bench_eval"]["cases"]["typical"]["open_and_draw_s_first"], lambda v: v < 1.0, "< 1 s", " s"),
]


def judge(benchmarks: dict, targets=TARGETS) -> list[dict]:
    """One verdict per target: PASS, FAIL, or FAIL with "missing" when the benchmark did not produce the figure."""
    out = []
    for t in targets:
        try:
            value = float(t.figure(benchmarks))
        except (KeyError, TypeError, StopIteration, ValueError):
            out.append({"target": t.name, "kind": t.kind, "wanted": t.wanted, "value": None, "verdict": "FAIL",
                        "why": "missing (the benchmark did not run or did not report it)"})
            continue
        out.append({"target": t.name, "kind": t.kind, "wanted": t.wanted, "value": value,
                    "verdict": "PASS" if t.test(value) else "FAIL"})
    return out


def line(v: dict) -> str:
    shown = "missing" if v["value"] is None else f"{v['value']:,.2f}"
    return f"{v['verdict']}  {v['target']}: {shown} (target {v['wanted']}; {v['kind']})"


def machine() -> dict:
    """Core count and CPU model, recorded beside machine-dependent verdicts."""
    model = ""
    try:
        with open("/proc/cpuinfo") as f:
            model = next((ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")), "")
    except OSError:
        pass
    return {"cores": os.cpu_count(), "cpu_model": model or "unknown"}
