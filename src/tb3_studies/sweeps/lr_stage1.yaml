# The learning rate of D2QN and D3QN on stage 1: 2 algorithms x 3 learning rates x 3 seeds = 18 trials of 300
# episodes, each checkpoint (every 25 episodes) validated on 40 goals of the stage-1 respawn sampler (seed 1), the
# best one evaluated on the 99 test goals of goals.txt. Run: make sweep SPEC=src/tb3_studies/sweeps/lr_stage1.yaml
presets: [stage_1]
algorithms: [d2qn, d3qn]
seeds: [0, 1, 2]
set:
  learning.optimizer.lr: [1.0e-3, 2.5e-4, 1.0e-4]
episodes: 300
save_every: 25
select: validation
validation_goals: 40
test_goals: null
trial_timeout_minutes: 240
