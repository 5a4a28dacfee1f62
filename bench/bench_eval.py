#!/usr/bin/env python3
"""Benchmark: open two run folders of 99 episodes in the tb3_eval_gui window and draw the first episode.

Generates the runs (tests/evalfixtures.py, stage 2, 4 obstacles) in a temporary folder, then times in one process
`MainWindow([run_a, run_b])` (read episodes.txt and every step file, metrics, statistics, tables, first episode)
plus the first paint of the plot. Two cases: "typical" (the toy robot at 0.15 m/s, tens of steps per episode) and
"long" (every episode a 500-step timeout, about 100 000 step lines); and "seeds" (two groups of three runs each,
`d3qn=RUN,RUN,RUN d2qn=RUN,RUN,RUN`, with the statistics across seeds), for which the headless grouped report
(`write_report`: statistics, tables, paths.png, distributions.png) is timed as well. Qt/pyqtgraph import and
QApplication start-up are timed separately. Target: open + draw < 1 s. Writes bench/results/eval.json (or --out).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

TARGET_S = 1.0
CASES = {"typical": {}, "long": {"speed": 0.001, "max_steps": 500}, "seeds": {"seeds": 3}}


def evalfixtures():
    """tests/evalfixtures.py, the test suite's run-folder generator, loaded from its file (tests/ is on sys.path
    under pytest only)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("evalfixtures", ROOT / "tests" / "evalfixtures.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # as an import would (dataclasses and pickle look modules up there)
    spec.loader.exec_module(module)
    return module


def make_runs(tmp, episodes, kw):
    """(run folders, window/report arguments) of one case."""
    fx = evalfixtures()
    if "seeds" in kw:
        a, b = fx.seed_groups(tmp, kw["seeds"], episodes)
        return a + b, ["d3qn=" + ",".join(map(str, a)), "d2qn=" + ",".join(map(str, b))]
    runs = fx.two_runs(tmp, episodes, **kw)
    return list(runs), [str(r) for r in runs]


def time_report(words, tmp, repeat):
    from tb3_eval_gui.report import write_report
    times = []
    for k in range(repeat):
        t = time.perf_counter()
        write_report(Path(tmp) / f"report{k}", words, log=open(os.devnull, "w"))
        times.append(time.perf_counter() - t)
    return times


def time_open(app, runs, repeat):
    from tb3_eval_gui.app import MainWindow
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        win = MainWindow(runs[1])
        win.show()
        app.processEvents()
        win.plot.grab()  # force the first paint of the plot
        times.append(time.perf_counter() - t)
        assert len(win.models) == len(runs[0]) and win.episode == 0
        win.close()
        win.deleteLater()
        app.processEvents()
    return times


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=99)
    ap.add_argument("--repeat", type=int, default=5, help="timed repetitions per case (first and median reported)")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "eval.json"))
    args = ap.parse_args()

    t = time.perf_counter()
    from PyQt5 import QtWidgets
    import pyqtgraph  # noqa: F401
    import tb3_eval_gui.app  # noqa: F401
    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication(["bench"])
    import_s = time.perf_counter() - t

    result = {"benchmark": "tb3_eval_gui: open runs (two, or two groups of three) and draw the first episode", "target_s": TARGET_S,
              "episodes_per_run": args.episodes, "qt_import_and_app_s": round(import_s, 4), "cases": {},
              "python": platform.python_version(), "machine": platform.machine(), "cpus": os.cpu_count(),
              "qt_platform": os.environ.get("QT_QPA_PLATFORM"), "when": time.strftime("%Y-%m-%dT%H:%M:%S")}
    ok = True
    for name, kw in CASES.items():
        with tempfile.TemporaryDirectory(prefix=f"bench_eval_{name}_") as tmp:
            runs = make_runs(tmp, args.episodes, kw)
            lines = sum(len((r / f"{i}.txt").read_text().splitlines()) - 1
                        for r in runs[0] for i in range(args.episodes))
            times = time_open(app, runs, args.repeat)
            report = time_report(runs[1], tmp, args.repeat) if "seeds" in kw else None
        first, med = times[0], statistics.median(times)
        ok &= first < TARGET_S
        result["cases"][name] = {"runs": len(runs[0]), "step_lines_total": lines,
                                 "open_and_draw_s_first": round(first, 4), "open_and_draw_s_median": round(med, 4),
                                 "all_s": [round(x, 4) for x in times], "meets_target": first < TARGET_S}
        print(f"{name}: open {len(runs[0])} x {args.episodes} episodes ({lines} step lines) + draw episode 0: "
              f"first {first:.3f} s, median {med:.3f} s (target < {TARGET_S} s)")
        if report:
            result["cases"][name]["grouped_report_s_median"] = round(statistics.median(report), 4)
            print(f"{name}: grouped report (2 groups x {len(runs[0]) // 2} seeds): median "
                  f"{statistics.median(report):.3f} s over {len(report)}")
    print(f"Qt + pyqtgraph import and QApplication: {import_s:.3f} s (once per process, not in the figures above)")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"-> {out}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
