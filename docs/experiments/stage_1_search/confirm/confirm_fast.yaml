# The search's confirmation (training/tune/stage_1/confirm.yaml, which the search writes) with fast: true and its own
# output folder; the preset and the validation goals are the committed copies in docs/experiments/stage_1_search/.
# Run from the repository root:
#   python -m tb3_studies.sweep docs/experiments/stage_1_search/confirm/confirm_fast.yaml
# The confirmation of docs/experiments/stage_1_search/stage_1_tuned.yaml, written by the search `python -m tb3_studies.tune
# src/tb3_studies/tune/stage_1.yaml`: d2qn and d3qn with 10 seeds the search never used, each chosen on the search's
# validation goals and tested on the task's test goals, each from the spawn point and chained (each from where the
# last one ended). Run:
#   python -m tb3_studies.sweep training/tune/stage_1/confirm.yaml
name: stage_1_tuned_confirm_fast
fast: true
presets: [docs/experiments/stage_1_search/stage_1_tuned.yaml]
algorithms: [d2qn, d3qn]
seeds: [8, 9, 10, 11, 12, 13, 14, 15, 16, 17]
episodes: 300
save_every: 100
select: validation
validation_goals: docs/experiments/stage_1_search/validation_goals.txt
test_goals: null
out: training/tune/stage_1/confirm_fast
trial_timeout_minutes: 720
chained_test: true
