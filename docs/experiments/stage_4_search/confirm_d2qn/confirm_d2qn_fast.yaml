# The D2QN half of the search's confirmation (training/tune/stage_4/confirm.yaml, which the search writes), with
# fast: true and its own output folder; the preset and the validation goals are the committed copies beside it.
# Run from the repository root: python -m tb3_studies.sweep docs/experiments/stage_4_search/confirm_d2qn/confirm_d2qn_fast.yaml
# The confirmation of training/tune/stage_4/stage_4_tuned.yaml, written by the search `python -m tb3_studies.tune
# src/tb3_studies/tune/stage_4.yaml`: d3qn and d2qn with 10 seeds the search never used, each chosen on the search's
# validation goals and tested on the task's test goals. Run:
#   python -m tb3_studies.sweep training/tune/stage_4/confirm.yaml
name: stage_4_tuned_confirm_d2qn_fast
fast: true
presets: [docs/experiments/stage_4_search/stage_4_tuned.yaml]
algorithms: [d2qn]
seeds: [8, 9, 10, 11, 12, 13, 14, 15, 16, 17]
episodes: 500
save_every: 100
select: validation
validation_goals: docs/experiments/stage_4_search/validation_goals.txt
test_goals: null
out: training/tune/stage_4/confirm_d2qn_fast
trial_timeout_minutes: 720
extra_test_goals: [goals_stage_4_free.txt]
