# Seed 003: what makes the trained DQN stop instead of wandering. Case 3 as printed against one change each: the
# epsilon schedule (floor 0.3 reached by episode 475; decaying to 0.05), the discount (0.99 against 0.8), the step
# limit (1000 against 500), the training length (2000 episodes against 475). Five training seeds each, tested for
# 10 episodes in wander_test; the verdict asks whether a change covers more than the printed settings. 30 trials:
# 25 of 475 episodes (about 100 s each at a load of 3-4 on this 2-core machine) and 5 of 2000.
# Run: make experiment NAME=seed003_sensitivity
name: seed003_sensitivity
paper: "Autonomous Wandering of Mobile Robot using Deep Q Learning"
claim: "the printed settings (case 3, Table 4.3) make the robot wander; changing the schedule, discount or step limit does not cover more"
claim_best: printed
paper_numbers: "none: the report's runs wander (SLAM maps, Figs. 5.1-5.3); ours stop after a few tens of centimetres"
episodes: 475
seeds: [0, 1, 2, 3, 4]
test_world: wander_test
test_episodes: 10
configs:
  - {label: printed, preset: seed003_case3, algorithm: dqn}
  - {label: eps_floor_475, preset: seed003_case3_eps475, algorithm: dqn}
  - {label: eps_to_005, preset: seed003_case3_eps005, algorithm: dqn}
  - {label: gamma_099, preset: seed003_case3_gamma099, algorithm: dqn}
  - {label: steps_1000, preset: seed003_case3_steps1000, algorithm: dqn}
  - {label: episodes_2000, preset: seed003_case3, algorithm: dqn, episodes: 2000}
