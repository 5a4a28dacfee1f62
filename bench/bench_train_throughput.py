"""Benchmark (not a test): in-process training throughput of the default loop, `train --fast` and `train_multi`.
Figures printed and written to bench/results/train_throughput.json.

    .venv/bin/python bench/bench_train_throughput.py [--stage 1] [--episodes 20] [--rounds 3] [--k 4]
    .venv/bin/python bench/bench_train_throughput.py --stage 3 --k 10 --episodes 60 --rounds 2   # the 10-seed case
    .venv/bin/python bench/bench_train_throughput.py --preset seed004 --algo dueling_dqn --only default fast \
        --out bench/results/train_throughput_seed004.json   # seed 004's dueling network (hidden head layers)

D3QN (or --preset / --algo), fixed noise, N episodes per seed, in interleaved rounds (every round runs each
contender once, on the same machine at about the same time), each a separate process timed by its own loop figure
(imports and simulator start left out):
  default    `train --seed 0`                         env steps per second
  fast       `train --seed 0 --fast`                  the same
  multi      `train_multi --seeds 0..K-1`             aggregate env steps per second of the K seeds
  separate   K default `train` processes, 2 at a time (the machine's 2 cores): per wave of 2 the sum of their
             rates; the aggregate is the mean over the waves
Ratios (medians over the rounds): fast / default (target >= 3), multi / separate (target >= 2) and multi / default
(target >= 8 at K = 10); `--only` runs some contenders (the ratios of those). With bench/results/update.json
(bench/bench_update.py) present, the multi figure is also set against the arithmetic ceiling: one seed-step costs at
least one update of one network at the FLOP floor.
"""
from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COMMON = ["--preset", "{preset}", "--algo", "{algo}", "--episodes", "{episodes}", "--save-every", "0",
          "--noise-seeding", "fixed", "--quiet", "--no-tensorboard"]
RATE = re.compile(r"\((\d+) steps/s\)")


STAGE = {"preset": "stage_1", "algo": "d3qn"}
NAMES = ("default", "fast", "multi", "separate")


def _start(module: str, args: list, episodes: int, save: Path) -> subprocess.Popen:
    cmd = [sys.executable, "-m", f"turtlebot3_dqn.{module}",
           *[a.format(episodes=episodes, **STAGE) for a in COMMON], "--save-dir", str(save), *args]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)


def _rate(proc: subprocess.Popen) -> float:
    out, err = proc.communicate(timeout=1800)
    m = RATE.search(out)
    if proc.returncode != 0 or not m:
        raise RuntimeError(f"{' '.join(proc.args)} failed: {out[-400:]} {err[-400:]}")
    return float(m.group(1))


def one_round(tmp: Path, r: int, episodes: int, k: int, only=NAMES) -> dict:
    rates = {}
    if "default" in only:
        rates["default"] = _rate(_start("train", ["--seed", "0"], episodes, tmp / f"default_{r}"))
    if "fast" in only:
        rates["fast"] = _rate(_start("train", ["--seed", "0", "--fast"], episodes, tmp / f"fast_{r}"))
    if "multi" in only:
        rates["multi"] = _rate(_start("train_multi", ["--seeds", *map(str, range(k))], episodes,
                                      tmp / f"multi_{r}"))
    if "separate" not in only:
        return rates
    waves = []
    for first in range(0, k, 2):
        procs = [_start("train", ["--seed", str(s)], episodes, tmp / f"separate_{r}_{s}")
                 for s in range(first, min(first + 2, k))]
        waves.append(sum(_rate(p) for p in procs))
    rates["separate"] = statistics.mean(waves)
    return rates


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--k", type=int, default=4)
    ap.add_argument("--stage", type=int, default=1, choices=(1, 2, 3, 4))
    ap.add_argument("--preset", help="a task preset instead of stage_N")
    ap.add_argument("--algo", default="d3qn")
    ap.add_argument("--only", nargs="+", choices=NAMES, default=list(NAMES), help="the contenders to run")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "train_throughput.json"))
    a = ap.parse_args()
    STAGE["preset"], STAGE["algo"] = a.preset or f"stage_{a.stage}", a.algo
    names = tuple(n for n in NAMES if n in a.only)
    rates = {n: [] for n in names}
    with tempfile.TemporaryDirectory(prefix="tb3_bench_throughput_") as tmp:
        for r in range(a.rounds):
            got = one_round(Path(tmp), r, a.episodes, a.k, names)
            for n in names:
                rates[n].append(got[n])
            print(f"round {r + 1}: " + ", ".join(f"{n} {got[n]:.0f}" for n in names) + " env steps/s", flush=True)
    med = {n: statistics.median(v) for n, v in rates.items()}
    result = {"stage": a.stage, "preset": STAGE["preset"], "algorithm": a.algo, "episodes": a.episodes,
              "rounds": a.rounds, "k": a.k, "steps_per_s": rates, "median_steps_per_s": med}
    for top, bottom in (("fast", "default"), ("multi", "separate"), ("multi", "default")):
        if top in med and bottom in med:
            result[f"ratio_{top}_over_{bottom}"] = med[top] / med[bottom]
    update = ROOT / "bench" / "results" / "update.json"
    if "multi" in med and update.exists():
        u = json.loads(update.read_text())
        floor = u["pins"]["avx2 (pinned)"]["floor_us"]
        result["arithmetic_ceiling_steps_per_s"] = 1e6 / floor
        result["multi_over_ceiling"] = med["multi"] / result["arithmetic_ceiling_steps_per_s"]
    head = f"{STAGE['preset']} {a.algo}, {a.episodes} episodes, {a.rounds} rounds (medians): "
    if names == NAMES:
        print(head + f"fast / default = {result['ratio_fast_over_default']:.2f}x ({med['fast']:.0f} / "
              f"{med['default']:.0f} steps/s); train_multi K={a.k} / {a.k} separate processes 2 at a time = "
              f"{result['ratio_multi_over_separate']:.2f}x ({med['multi']:.0f} / {med['separate']:.0f} aggregate "
              f"steps/s); train_multi / default = {result['ratio_multi_over_default']:.2f}x")
    else:
        print(head + ", ".join(f"{n} {med[n]:.0f}" for n in names) + " env steps/s" + "".join(
            f"; {k[6:].replace('_over_', ' / ')} = {v:.2f}x" for k, v in result.items() if k.startswith("ratio_")))
    if "multi_over_ceiling" in result:
        print(f"arithmetic ceiling (one update per seed-step at the FLOP floor of {u['stage']}): "
              f"{result['arithmetic_ceiling_steps_per_s']:.0f} seed-steps/s; train_multi reaches "
              f"{100 * result['multi_over_ceiling']:.0f} % of it")
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
