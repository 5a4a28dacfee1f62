# The search's confirmation (training/tune/stage_3/confirm.yaml, which the search writes) with fast: true,
# chained_test: true and its own output folder; the preset and the validation goals are the committed copies in
# docs/experiments/stage_3_search/. Run from the repository root:
#   python -m tb3_studies.sweep docs/experiments/stage_3_search/confirm/confirm_fast.yaml
# The confirmation of training/tune/stage_3/stage_3_tuned.yaml, written by the search `python -m tb3_studies.tune
# src/tb3_studies/tune/stage_3.yaml`: d3qn and d2qn with 10 seeds the search never used, each chosen on the search's
# validation goals and tested on the task's test goals. Run:
#   python -m tb3_studies.sweep training/tune/stage_3/confirm.yaml
name: stage_3_tuned_confirm_fast
fast: true
chained_test: true
presets: [docs/experiments/stage_3_search/stage_3_tuned.yaml]
algorithms: [d3qn, d2qn]
seeds: [8, 9, 10, 11, 12, 13, 14, 15, 16, 17]
episodes: 600
save_every: 100
select: validation
validation_goals: docs/experiments/stage_3_search/validation_goals.txt
test_goals: null
out: training/tune/stage_3/confirm_fast
trial_timeout_minutes: 720
