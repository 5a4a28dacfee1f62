"""`make bench` judges its own figures: PASS / FAIL per target, missing figures fail, the machine is recorded."""
import targets  # bench/targets.py (pytest.ini puts bench/ on sys.path)


def figures(core=9000.0, trips=1100.0, rtf1=1.0, ratio=30.0, drl=15.0, draw=0.2, fast=3.5, multi=2.5):
    return {"bench_sim": {"core": {f"stage_{i}": {"periods_per_s": core} for i in range(1, 5)},
                          "lockstep": {"odom": {"round_trips_per_s": trips}, "simtime": {"round_trips_per_s": trips}},
                          "real_time": {"rtf_1": {"real_time_factor": rtf1}, "rtf_10": {"real_time_factor": 10.0}}},
            "bench_dqn": {f"update_ratio_{a}": {"targets": {"ratio": ratio}} for a in ("dqn", "d3qn")},
            "bench_drl": {"tb3_drl_99_goals": [{"stage": 1, "wall_seconds": drl}, {"stage": 3, "wall_seconds": drl}]},
            "bench_eval": {"cases": {"typical": {"open_and_draw_s_first": draw}}},
            "bench_train_throughput": {"ratio_fast_over_default": fast, "ratio_multi_over_separate": multi}}


def test_all_targets_met_pass():
    verdicts = targets.judge(figures())
    assert len(verdicts) == len(targets.TARGETS) and all(v["verdict"] == "PASS" for v in verdicts)
    assert {v["kind"] for v in verdicts} == {targets.RELATIVE, targets.MACHINE}


def test_a_missed_target_and_a_missing_figure_fail():
    verdicts = {v["target"]: v for v in targets.judge(figures(rtf1=0.8, ratio=12.0))}
    assert verdicts["real-time mode holds real_time_factor 1"]["verdict"] == "FAIL"
    assert verdicts["minibatch targets, batched vs the reference's per-sample loop (dqn)"]["verdict"] == "FAIL"
    f = figures()
    del f["bench_eval"]
    missing = [v for v in targets.judge(f) if v["verdict"] == "FAIL"]
    assert len(missing) == 1 and missing[0]["value"] is None and "missing" in targets.line(missing[0])
    assert targets.line(missing[0]).startswith("FAIL")


def test_machine_is_recorded():
    m = targets.machine()
    assert m["cores"] >= 1 and m["cpu_model"]
