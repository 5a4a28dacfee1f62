# Seed 003's comparison of its three reward cases (Tables 5.1-5.3): case 3 adds the exploration reward (40 points per
# episode at +10) to case 2's action rewards; case 1 pays 0.5 for every action. DQN, 8 sector minima, 6 actions, the
# Waffle Pi, trained 475 episodes (Table 4.3) in the seeded random room wander_train, tested for 10 episodes of 500
# steps (100 s) each in the unseen hexagonal arena wander_test, three training seeds per case.
# Run: make experiment NAME=seed003_wander_cases
name: seed003_wander_cases
paper: "Autonomous Wandering of Mobile Robot using Deep Q Learning"
claim: "with the exploration reward (case 3) the robot covers more of the environment than in cases 1 and 2"
claim_best: case3
paper_numbers: "none: SLAM maps of the test runs (Figs. 5.1-5.3), and 'the curve almost flattens after episode 355' (Fig. 5.4)"
episodes: 475
seeds: [0, 1, 2]
test_world: wander_test
test_episodes: 10
plateau_reference: 355
configs:
  - {label: case1, preset: seed003_case1, algorithm: dqn}
  - {label: case2, preset: seed003_case2, algorithm: dqn}
  - {label: case3, preset: seed003_case3, algorithm: dqn}
