# Seed 003's dynamic test: wander_test (the same walls, pillars and spawn; tests/test_worlds_extra.py checks that
# they are equal) with two boxes that change position while the robot wanders, as the report's last test "by
# changing the position of obstacles in real-time". The report gives no sizes, paths or speeds; chosen: two
# 0.3 x 0.3 x 0.5 m boxes (a person's footprint) shuttling at 0.1 m/s (the reference's moving-obstacle step, 0.01 m
# per 0.1 s of sim time) along the middle of the corridors between the pillar rows, one east-west at y = 0.55
# (x -1.5..1.45: a leg ends within its 0.05 m tolerance), one north-south at x = 0.55 (y 1.5..-1.45); the
# corridors are 0.8 m wide between pillar faces, so a box leaves 0.25 m on each side and the robot goes around it. Both are tracked, so step files carry them.
name: wander_test_dynamic
robot:
  model: waffle_pi
  pose: {x: -1.65, y: -0.5, yaw: 0.0}
models:
  - name: ground_plane
    static: true
  - name: turtlebot3_world
    static: true
    shapes:
      # wall k: inner face normal at 30 + 60 k degrees, centre 2.175 m out (inner face 2.1, outer 2.25)
      - {name: wall_0, type: box, size: [2.6, 0.15, 0.5], pos: [1.8836, 1.0875, 0.25], yaw_deg: -60, color: [0.6, 0.45, 0.3, 1]}
      - {name: wall_1, type: box, size: [2.6, 0.15, 0.5], pos: [0.0, 2.175, 0.25], yaw_deg: 0, color: [0.6, 0.45, 0.3, 1]}
      - {name: wall_2, type: box, size: [2.6, 0.15, 0.5], pos: [-1.8836, 1.0875, 0.25], yaw_deg: 60, color: [0.6, 0.45, 0.3, 1]}
      - {name: wall_3, type: box, size: [2.6, 0.15, 0.5], pos: [-1.8836, -1.0875, 0.25], yaw_deg: 120, color: [0.6, 0.45, 0.3, 1]}
      - {name: wall_4, type: box, size: [2.6, 0.15, 0.5], pos: [0.0, -2.175, 0.25], yaw_deg: 180, color: [0.6, 0.45, 0.3, 1]}
      - {name: wall_5, type: box, size: [2.6, 0.15, 0.5], pos: [1.8836, -1.0875, 0.25], yaw_deg: 240, color: [0.6, 0.45, 0.3, 1]}
      # the pillars, named as in turtlebot3_world's model.sdf (column, row)
      - {name: one_one, type: cylinder, radius: 0.15, length: 0.5, pos: [-1.1, -1.1, 0.25], color: [1, 1, 1, 1]}
      - {name: one_two, type: cylinder, radius: 0.15, length: 0.5, pos: [-1.1, 0.0, 0.25], color: [1, 1, 1, 1]}
      - {name: one_three, type: cylinder, radius: 0.15, length: 0.5, pos: [-1.1, 1.1, 0.25], color: [1, 1, 1, 1]}
      - {name: two_one, type: cylinder, radius: 0.15, length: 0.5, pos: [0.0, -1.1, 0.25], color: [1, 1, 1, 1]}
      - {name: two_two, type: cylinder, radius: 0.15, length: 0.5, pos: [0.0, 0.0, 0.25], color: [1, 1, 1, 1]}
      - {name: two_three, type: cylinder, radius: 0.15, length: 0.5, pos: [0.0, 1.1, 0.25], color: [1, 1, 1, 1]}
      - {name: three_one, type: cylinder, radius: 0.15, length: 0.5, pos: [1.1, -1.1, 0.25], color: [1, 1, 1, 1]}
      - {name: three_two, type: cylinder, radius: 0.15, length: 0.5, pos: [1.1, 0.0, 0.25], color: [1, 1, 1, 1]}
      - {name: three_three, type: cylinder, radius: 0.15, length: 0.5, pos: [1.1, 1.1, 0.25], color: [1, 1, 1, 1]}
  - name: mover_ew
    pose: {x: -1.5, y: 0.55}
    shapes:
      - {name: box, type: box, size: [0.3, 0.3, 0.5], pos: [0.0, 0.0, 0.25], color: [0.8, 0.2, 0.2, 1]}
    motion:
      type: waypoints
      period: 0.1          # s of sim time per step
      tolerance: 0.05
      start: [-1.5, 0.55]
      steps:               # [dx, dy] per step, then the target [x, y] that ends the state
        - [ 0.01, 0.0,  1.5, 0.55]
        - [-0.01, 0.0, -1.5, 0.55]
  - name: mover_ns
    pose: {x: 0.55, y: 1.5}
    shapes:
      - {name: box, type: box, size: [0.3, 0.3, 0.5], pos: [0.0, 0.0, 0.25], color: [0.2, 0.2, 0.8, 1]}
    motion:
      type: waypoints
      period: 0.1
      tolerance: 0.05
      start: [0.55, 1.5]
      steps:
        - [0.0, -0.01, 0.55, -1.5]
        - [0.0,  0.01, 0.55,  1.5]
tracked:
  - {label: mover_ew, model: mover_ew}
  - {label: mover_ns, model: mover_ns}
