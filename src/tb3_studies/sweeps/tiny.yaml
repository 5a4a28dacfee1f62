# A few-minute sweep (the README's measurements and TensorBoard screenshot): D3QN on stage 1, two learning rates x
# two seeds, 30 episodes each, the checkpoint chosen on 10 validation goals and evaluated on the first 10 test goals.
# Run: make sweep SPEC=src/tb3_studies/sweeps/tiny.yaml
presets: [stage_1]
algorithms: [d3qn]
seeds: [0, 1]
set:
  learning.optimizer.lr: [1.0e-3, 2.5e-4]
episodes: 30
save_every: 10
validation_goals: 10
test_goals: 10
