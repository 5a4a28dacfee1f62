"""The experiment's verdict across training seeds (tb3_studies.seed_verdict): holds / refuted / not shown / not
testable on per-seed scores, the claim's measure in the spec, and seed 002's measure (the first episode with a
positive average reward) on hand-made training CSVs and end to end."""
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from tb3_studies import experiment
from tb3_studies.reward_onset import Onset, episodes_to_plateau, episodes_to_positive_reward, first_positive_episode
from tb3_studies.seed_verdict import COVERAGE, MEASURES, ONSET, PLATEAU, TEST_SUCCESS, Scores, judge, markdown_lines

HEADER = "episode,score,max_q,epsilon,steps,goals,outcome,sim_seconds,wall_seconds\n"


def training_csv(path, scores):
    path.write_text(HEADER + "".join(f"{i + 1},{s},0.5,0.9,100,0,collision,20.0,0.5\n"
                                     for i, s in enumerate(scores)))
    return path


def test_first_positive_average_reward_on_a_hand_made_training_csv(tmp_path):
    # 60 episodes at -10, then +30: the 50-episode average at episode 60 + k holds k episodes at +30, and
    # 30 k - 10 (50 - k) > 0 first at k = 13, so episode 73
    path = training_csv(tmp_path / "training.csv", [-10.0] * 60 + [30.0] * 60)
    assert episodes_to_positive_reward(path, 120) == Onset(73, False)
    assert episodes_to_positive_reward(path, 70) == Onset(70, True)  # cut at 70 episodes: censored there
    assert episodes_to_positive_reward(path, 120, window=1) == Onset(61, False)
    # an average of exactly 0 is not positive; never positive: censored at the experiment's episode count
    zero = training_csv(tmp_path / "zero.csv", [-1.0, 1.0] * 40)
    assert first_positive_episode(np.arange(1, 81), [-1.0, 1.0] * 40, window=2) is None
    assert episodes_to_positive_reward(zero, 80, window=2) == Onset(80, True)
    # positive from the first full window on: its last episode
    assert episodes_to_positive_reward(training_csv(tmp_path / "good.csv", [5.0] * 80), 80) == Onset(50, False)
    with pytest.raises(ValueError, match=r"good\.csv: 80 episodes, but the experiment trains 100"):
        episodes_to_positive_reward(tmp_path / "good.csv", 100)
    (tmp_path / "bad.csv").write_text("episode,score\n1,2\n")
    with pytest.raises(ValueError, match=r"bad\.csv: not a training CSV"):
        episodes_to_positive_reward(tmp_path / "bad.csv", 1)


def test_episodes_to_the_plateau_on_a_hand_made_training_csv(tmp_path):
    # a ramp from 0 to 100 over episodes 1-200, then flat to 400: the 50-episode average rises from 12.31 (episode
    # 50: the mean of episodes 1-50) to 100; 90 % of that rise is 91.23, first reached at episode 208 (the mean of
    # 159..208: the ramp's last 42 values and 8 at 100)
    ramp = list(np.linspace(0, 100, 200)) + [100.0] * 200
    path = training_csv(tmp_path / "ramp.csv", ramp)
    found = episodes_to_plateau(path, 400)
    assert found == Onset(208, False), found
    flat = training_csv(tmp_path / "flat.csv", [3.0] * 150)
    assert episodes_to_plateau(flat, 150) == Onset(150, True)  # no rise: censored at the episode count
    with pytest.raises(ValueError, match=r"flat\.csv: 150 episodes, but the experiment trains 200"):
        episodes_to_plateau(flat, 200)
    # a plateau measure is judged like the onset: lower is better, 50 episodes practical
    j = judge("env1", scores(PLATEAU, env1=[300, 320, 340, 360, 380], env2=[600, 620, 640, 660, 680]))
    assert j.verdict.startswith("holds: env1 is better than every other configuration on episodes to the plateau"), \
        j.verdict
    text = "\n".join(markdown_lines(judge("env1", scores(ONSET, env1=[1, 2, 3, 4, 5], env2=[1, 2, 3, 4, 5])), [j]))
    assert "Also measured (not judged): **episodes to the plateau**" in text
    assert "| env1 vs env2 | 5, 5 | -300 [" in text, text  # the pairs of a training measure beside the claim


def scores(measure, **configs):
    return Scores(MEASURES[measure], {k: dict(enumerate(v)) for k, v in configs.items()})


def test_the_verdict_holds_refutes_or_does_not_show_across_seeds():
    good, bad = [0.9, 0.8, 0.85, 0.95, 0.88, 0.9], [0.5, 0.6, 0.55, 0.52, 0.58, 0.6]
    s = scores(TEST_SUCCESS, a=bad, b=good, c=bad)
    holds = judge("b", s)
    assert holds.verdict.startswith("holds: b is better than every other configuration on test-goal success across "
                                    "seeds (IQM a "), holds.verdict
    assert "b - a +" in holds.verdict and "P(b better) 1.00" in holds.verdict
    refuted = judge("a", s)
    assert refuted.verdict.startswith("refuted: b better than a on test-goal success"), refuted.verdict
    # a and c are the same within seed noise: not shown, with why
    close = judge("a", scores(TEST_SUCCESS, a=bad, c=[v + 0.01 for v in bad]))
    assert close.verdict.startswith("not shown: a is not better than c on test-goal success across seeds (vs c: "), \
        close.verdict
    # an interval that excludes 0 but a difference below the practical threshold (5 pp) is no win either
    small = judge("a", scores(TEST_SUCCESS, a=[0.58] * 5, c=[0.55] * 5))
    assert small.comparisons[0].iqm_diff.low > 0, small.comparisons[0]
    assert "below the threshold 0.05" in small.verdict and small.verdict.startswith("not shown"), small.verdict
    # fewer than 5 seeds in any configuration: no interval, no verdict
    few = judge("b", scores(TEST_SUCCESS, a=bad, b=good[:4]))
    assert few.verdict.startswith("not testable at 4 seeds (intervals need >= 5 per configuration; IQM of "
                                  "test-goal success: a 56.2 %, b 87.5 %)"), few.verdict
    assert judge("b", scores(TEST_SUCCESS, b=good)).verdict.startswith("not tested")


def test_lower_is_better_for_the_episodes_to_a_positive_reward_and_censored_seeds_are_counted():
    s = scores(ONSET, env1=[120, 150, 130, 160, 140, 125, 135, 145, 155, 1000],
               env2=[400, 450, 500, 1000, 420, 480, 460, 1000, 440, 430])
    s.censored = {"env1": [9], "env2": [3, 7]}
    j = judge("env1", s)
    assert j.verdict.startswith("holds: env1 is better than every other configuration on episodes to a positive "
                                "average reward across seeds (IQM env1 142, env2 460; env1 - env2 -318 ["), j.verdict
    assert judge("env2", s).verdict.startswith("refuted: env1 better than env2")
    text = "\n".join(markdown_lines(j))
    assert "| env1 | 10 (1 censored) | 142 [" in text and "s9 1000 (censored)" in text
    assert "| env2 | 10 (2 censored) | 460 [" in text and "lower is better" in text
    assert "| env1 vs env2 | 10, 10 | -318 [" in text and "| env1 better |" in text
    assert "practical threshold, 50 episodes" in text
    # 40 episodes apart: the interval excludes 0, but less than one 50-episode window
    near = judge("env1", scores(ONSET, env1=[100, 101, 102, 103, 104], env2=[140, 141, 142, 143, 144]))
    assert near.verdict.startswith("not shown") and "below the threshold 50" in near.verdict, near.verdict


def spec_file(tmp_path, extra="", configs="  - {label: a, preset: stage_1, algorithm: dqn}\n"
                                          "  - {label: b, preset: stage_2, algorithm: dqn}\n"):
    path = tmp_path / "spec.yaml"
    path.write_text(f"name: x\npaper: p\nclaim: c\nclaim_best: a\npaper_numbers: n\nepisodes: 5\nseeds: [0]\n{extra}"
                    f"configs:\n{configs}")
    return path


def test_the_claims_measure_in_a_spec(tmp_path):
    assert experiment.load_spec(spec_file(tmp_path)).claim_metric == TEST_SUCCESS
    assert experiment.load_spec(spec_file(tmp_path, f"claim_metric: {ONSET}\n")).claim_metric == ONSET
    wander = ("  - {label: a, preset: seed003_case1, algorithm: dqn}\n"
              "  - {label: b, preset: seed003_case3, algorithm: dqn}\n")
    assert experiment.load_spec(spec_file(tmp_path, configs=wander)).claim_metric == COVERAGE
    with pytest.raises(experiment.ExperimentError, match=r"spec\.yaml: claim_metric: 'coverage' is not one of "
                                                          r"test_success, episodes_to_positive_reward, episodes_to_plateau \(for goal"):
        experiment.load_spec(spec_file(tmp_path, "claim_metric: coverage\n"))
    with pytest.raises(experiment.ExperimentError, match=r"claim_metric: 'test_success' is not one of coverage, "
                                                          r"episodes_to_positive_reward, episodes_to_plateau \(for wander tasks\)"):
        experiment.load_spec(spec_file(tmp_path, "claim_metric: test_success\n", configs=wander))
    mixed = "  - {label: a, preset: stage_1, algorithm: dqn}\n  - {label: b, preset: seed003_case3, algorithm: dqn}\n"
    with pytest.raises(experiment.ExperimentError, match="configs: mixes goal and wander tasks"):
        experiment.load_spec(spec_file(tmp_path, configs=mixed))
    with pytest.raises(experiment.ExperimentError, match="claim_metric: must be str"):
        experiment.load_spec(spec_file(tmp_path, "claim_metric: 3\n"))


@pytest.mark.slow
def test_seed002_smoke_experiment_reports_the_episodes_to_a_positive_reward(tmp_path):
    """The shipped seed-002 spec, cut to its smoke check (one seed, 3 episodes: the 50-episode average is never
    defined, so both seeds are censored at 3), through real trainings and evaluations to the report."""
    work = tmp_path / "work"
    res = subprocess.run([sys.executable, "-m", "tb3_studies.experiment", "seed002_env1_vs_env2", "--smoke", "--jobs",
                          "2", "--work", str(work)], capture_output=True, text=True, timeout=900,
                         env={**os.environ, "QT_QPA_PLATFORM": "offscreen"})
    assert res.returncode == 0, res.stdout + res.stderr
    verdict = ("**Verdict: not testable at 1 seed (intervals need >= 5 per configuration; IQM of episodes to a "
               "positive average reward: env1 3, env2 3)**")
    assert verdict in res.stdout, res.stdout
    report = (work / "report" / "report.md").read_text()
    assert verdict in report
    assert textwrap.dedent("""\
        | config | seeds | IQM [95 % CI] | mean | per seed |
        |---|---|---|---|---|
        | env1 | 1 (1 censored) | 3 | 3 | s0 3 (censored) |
        | env2 | 1 (1 censored) | 3 | 3 | s0 3 (censored) |""") in report
    assert "Also measured (not judged): **test-goal success**" in report
    assert "Also measured (not judged): **episodes to the plateau**" in report  # 3 episodes: no curve, censored
    assert "Not compared (no other configuration ran their test goals): env1, env2." in report


def test_a_configuration_may_train_for_its_own_number_of_episodes(tmp_path):
    configs = ("  - {label: a, preset: stage_1, algorithm: dqn}\n"
               "  - {label: b, preset: stage_1, algorithm: dqn, episodes: 20}\n")
    spec = experiment.load_spec(spec_file(tmp_path, configs=configs))
    trials = experiment.experiment_trials(spec, tmp_path / "work")
    assert [(t.name, t.episodes) for t in trials] == [("a_s0", 5), ("b_s0", 20)]
    assert experiment.episodes_text(spec) == "5 episodes (b: 20)"
    assert experiment.smoke_experiment(spec).config_episodes == ()  # the smoke check trains every configuration alike
    for bad in ("0", "true", "'x'"):
        with pytest.raises(experiment.ExperimentError, match=r"configs\[1\]\.episodes: must be an integer >= 1"):
            experiment.load_spec(spec_file(tmp_path, configs=configs.replace("episodes: 20", f"episodes: {bad}")))
    with pytest.raises(experiment.ExperimentError, match=r"configs\[1\]: must be \{label, preset, algorithm\} and "
                                                          r"optionally episodes"):
        experiment.load_spec(spec_file(tmp_path, configs=configs.replace("episodes: 20", "episode: 20")))
