# The stage-3 comparison of the shipped models as one sweep: D2QN and D3QN x 3 training seeds on the reference stage
# 3 (the turning group of four cylinders), 800 episodes each (the shipped trainings ran 500-800 before the plateau
# rule or the time budget stopped them), a checkpoint every 25 episodes validated on 40 goals of the stage-3
# respawn sampler (seed 1), the best one evaluated on the 99 test goals of goals.txt (tools/ship_models.py's rule).
# 6 trials of about 50 min each on one core. Run: make sweep SPEC=src/tb3_studies/sweeps/stage3_seeds.yaml
presets: [stage_3]
algorithms: [d2qn, d3qn]
seeds: [0, 1, 2]
episodes: 800
save_every: 25
select: validation
validation_goals: 40
test_goals: null
trial_timeout_minutes: 600
