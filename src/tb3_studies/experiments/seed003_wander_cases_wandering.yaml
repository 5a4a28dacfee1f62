# Seed 003's comparison of its three reward cases (Tables 5.1-5.3) again, at 10 training seeds, with the settings
# that made the trained robot wander in seed003_wander_fixes: rotations at +-1.5 rad/s and discount 0.99
# (presets seed003_caseN_wander; as printed, every policy stopped or dithered beside the first obstacle, so
# seed003_wander_cases compares policies that do not wander). Otherwise as seed003_wander_cases: DQN, 475 episodes in
# wander_train, 10 test episodes of 100 s in the unseen wander_test. 30 trials of about 150 s each with --fast on
# this 2-core machine, two at a time: about 40 min.
# Run: make experiment NAME=seed003_wander_cases_wandering
name: seed003_wander_cases_wandering
paper: "Autonomous Wandering of Mobile Robot using Deep Q Learning"
claim: "with the exploration reward (case 3) the robot covers more of the environment than in cases 1 and 2"
claim_best: case3
paper_numbers: "none: SLAM maps of the test runs (Figs. 5.1-5.3), and 'the curve almost flattens after episode 355' (Fig. 5.4)"
episodes: 475
fast: true
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
test_world: wander_test
test_episodes: 10
plateau_reference: 355
configs:
  - {label: case1, preset: seed003_case1_wander, algorithm: dqn}
  - {label: case2, preset: seed003_case2_wander, algorithm: dqn}
  - {label: case3, preset: seed003_case3_wander, algorithm: dqn}
