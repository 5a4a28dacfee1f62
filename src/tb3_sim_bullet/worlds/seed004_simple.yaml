# Seed 004's simple world ("Deep Reinforcement Learning Based Mobile Robot Navigation in Unknown Indoor
# Environments"): a walled room with 8 box obstacles placed regularly, the robot starting in the middle. The paper
# gives no dimensions; chosen (README, "The worlds"): the stage-4 plaza's 5 x 5 m room (4.7 x 4.7 m free, where the
# seed004 preset has been measured), eight 0.4 x 0.4 x 0.5 m boxes on a ring 1.2 m out (the corners and edge
# midpoints of a 2.4 m square): 0.8 m between neighbours, 0.95 m from a box to a wall, the robot 1.0 m from the
# nearest box faces. Training goals: goals_seed004_simple_train.txt; test goals: goals_seed004_simple.txt.
name: seed004_simple
robot:
  model: burger
  pose: {x: 0.0, y: 0.0, yaw: 0.0}
models:
  - name: ground_plane
    static: true
  - name: walls
    static: true
    shapes:
      - {name: north, type: box, size: [5.0, 0.15, 0.5], pos: [0.0, 2.425, 0.25], color: [0.6, 0.45, 0.3, 1]}
      - {name: south, type: box, size: [5.0, 0.15, 0.5], pos: [0.0, -2.425, 0.25], color: [0.6, 0.45, 0.3, 1]}
      - {name: west, type: box, size: [5.0, 0.15, 0.5], pos: [-2.425, 0.0, 0.25], yaw_deg: 90, color: [0.6, 0.45, 0.3, 1]}
      - {name: east, type: box, size: [5.0, 0.15, 0.5], pos: [2.425, 0.0, 0.25], yaw_deg: 90, color: [0.6, 0.45, 0.3, 1]}
  - name: boxes
    static: true
    shapes:
      - {name: box_ne, type: box, size: [0.4, 0.4, 0.5], pos: [1.2, 1.2, 0.25], color: [0.55, 0.4, 0.25, 1]}
      - {name: box_n, type: box, size: [0.4, 0.4, 0.5], pos: [0.0, 1.2, 0.25], color: [0.55, 0.4, 0.25, 1]}
      - {name: box_nw, type: box, size: [0.4, 0.4, 0.5], pos: [-1.2, 1.2, 0.25], color: [0.55, 0.4, 0.25, 1]}
      - {name: box_w, type: box, size: [0.4, 0.4, 0.5], pos: [-1.2, 0.0, 0.25], color: [0.55, 0.4, 0.25, 1]}
      - {name: box_sw, type: box, size: [0.4, 0.4, 0.5], pos: [-1.2, -1.2, 0.25], color: [0.55, 0.4, 0.25, 1]}
      - {name: box_s, type: box, size: [0.4, 0.4, 0.5], pos: [0.0, -1.2, 0.25], color: [0.55, 0.4, 0.25, 1]}
      - {name: box_se, type: box, size: [0.4, 0.4, 0.5], pos: [1.2, -1.2, 0.25], color: [0.55, 0.4, 0.25, 1]}
      - {name: box_e, type: box, size: [0.4, 0.4, 0.5], pos: [1.2, 0.0, 0.25], color: [0.55, 0.4, 0.25, 1]}
tracked: []
