# Seed 003: candidate fixes for the trained DQN that stops or dithers beside the first obstacle instead of wandering
# (docs/experiments.md, "What the policies do at the end"). Case 3 as printed against: double Q-learning (D2QN; the
# stuck policies' Q(stop) lies far above the value of stopping for ever, an overestimate), rotations at 1.5 rad/s
# (a turn away from a wall inside the 0.8 discount's horizon), and the fast rotations with discount 0.99. Five
# training seeds each, 475 episodes, tested for 10 episodes in wander_test; the reactive baseline covers 46.8 %.
# 20 trials of about 100-300 s each on this 2-core machine with train.py's default update; they train with --fast.
# Run: make experiment NAME=seed003_wander_fixes
name: seed003_wander_fixes
paper: "Autonomous Wandering of Mobile Robot using Deep Q Learning"
claim: "the printed settings (case 3, Table 4.3) cover the test arena as well as the candidate fixes"
claim_best: printed
paper_numbers: "none: the report's runs wander (SLAM maps, Figs. 5.1-5.3); ours stop or dither beside the first obstacle"
episodes: 475
fast: true
seeds: [0, 1, 2, 3, 4]
test_world: wander_test
test_episodes: 10
configs:
  - {label: printed, preset: seed003_case3, algorithm: dqn}
  - {label: d2qn, preset: seed003_case3, algorithm: d2qn}
  - {label: fast_rotation, preset: seed003_case3_fast_rotation, algorithm: dqn}
  - {label: fast_rotation_gamma_099, preset: seed003_case3_fast_rotation_gamma099, algorithm: dqn}
