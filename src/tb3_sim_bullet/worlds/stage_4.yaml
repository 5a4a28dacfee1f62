# Stage 4: the "plaza" (Gazebo model turtlebot3_plaza): 5 x 5 m outer walls (4.7 x 4.7 m free inside), eight 1 m inner
# walls, and two cylinders r 0.12 following the reference's waypoint loops (nodes combination_obstacle_1 / _2, here
# on sim time: one step per 0.1 s). Set scripted_motion false to let those nodes drive them instead.
# The reference models sit at z = 0 with the cylinder centred on them; here the cylinder spans z 0..0.25 (where
# Gazebo's physics leaves it), so its top is above the 0.182 m scan plane.
name: stage_4
robot:
  name: turtlebot3_burger
  model: burger
  pose: {x: -0.7, y: 0.0, yaw: 0.0}
models:
  - name: ground_plane
    static: true
  - name: turtlebot3_plaza
    static: true
    shapes:
      - {name: Wall_0,  type: box, size: [5.0, 0.15, 0.5], pos: [-2.425, 0.0, 0.25], yaw_deg: 90}
      - {name: Wall_3,  type: box, size: [5.0, 0.15, 0.5], pos: [2.425, 0.0, 0.25], yaw_deg: -90}
      - {name: Wall_2,  type: box, size: [5.0, 0.15, 0.5], pos: [0.0, 2.425, 0.25]}
      - {name: Wall_4,  type: box, size: [5.0, 0.15, 0.5], pos: [0.0, -2.425, 0.25], yaw_deg: 180}
      - {name: Wall_7,  type: box, size: [1.0, 0.15, 0.5], pos: [-1.064, 1.548, 0.25]}
      - {name: Wall_9,  type: box, size: [1.0, 0.15, 0.5], pos: [-1.502, 0.092, 0.25], yaw_deg: -90}
      - {name: Wall_11, type: box, size: [1.0, 0.15, 0.5], pos: [-1.937, -1.467, 0.25]}
      - {name: Wall_13, type: box, size: [1.0, 0.15, 0.5], pos: [-0.220, -1.866, 0.25], yaw_deg: -90}
      - {name: Wall_15, type: box, size: [1.0, 0.15, 0.5], pos: [1.195, -1.002, 0.25], yaw_deg: 90}
      - {name: Wall_17, type: box, size: [1.0, 0.15, 0.5], pos: [1.288, 1.930, 0.25], yaw_deg: -90}
      - {name: Wall_19, type: box, size: [1.0, 0.15, 0.5], pos: [1.91128, 0.4632, 0.25]}
      - {name: Wall_21, type: box, size: [1.0, 0.15, 0.5], pos: [0.204, 0.215, 0.25], yaw_deg: -90}
  - name: obstacle_1
    pose: {x: 2.0, y: 2.0}
    shapes:
      - {name: cylinder, type: cylinder, radius: 0.12, length: 0.25, pos: [0.0, 0.0, 0.125]}
    motion:
      type: waypoints
      period: 0.1        # s of sim time per step
      tolerance: 0.05    # per axis, for the target and the start-point re-sync
      start: [2.0, 2.0]
      steps:             # [dx, dy] per step, then the target [x, y] that ends the state
        - [-0.005, -0.012,  1.5,  0.8]
        - [-0.010,  0.007,  0.5,  1.5]
        - [-0.008, -0.002, -0.3,  1.3]
        - [-0.007, -0.005, -1.0,  0.8]
        - [-0.010,  0.007, -2.0,  1.5]
        - [-0.002, -0.007, -2.2,  0.8]
        - [ 0.004, -0.011, -1.8, -0.3]
        - [ 0.003, -0.007, -1.5, -1.0]
        - [ 0.009,  0.007, -0.6, -0.3]
        - [ 0.011, -0.011,  0.5, -1.4]
        - [ 0.006, -0.006,  1.1, -2.0]
        - [ 0.009,  0.010,  2.0, -1.0]
        - [-0.008,  0.010,  1.2,  0.0]
        - [-0.007,  0.005,  0.5,  0.5]
        - [ 0.017,  0.008,  2.2,  1.3]
        - [-0.002,  0.007,  2.0,  2.0]
  - name: obstacle_2
    pose: {x: -2.0, y: -2.0}
    shapes:
      - {name: cylinder, type: cylinder, radius: 0.12, length: 0.25, pos: [0.0, 0.0, 0.125]}
    motion:
      type: waypoints
      period: 0.1
      tolerance: 0.05
      start: [-2.0, -2.0]
      steps:
        - [ 0.007, -0.001,  -1.3, -2.1]
        - [ 0.009,  0.009,  -0.4, -1.2]
        - [-0.006,  0.006,  -1.0, -0.6]
        - [ 0.008, -0.001,  -0.2, -0.7]
        - [ 0.013, -0.013,   1.1, -2.0]
        - [ 0.009,  0.010,   2.0, -1.0]
        - [-0.008,  0.010,   1.2,  0.0]
        - [-0.007,  0.020,   0.5,  2.0]
        - [-0.013, -0.001,  -2.1,  1.8]
        - [ 0.008, -0.008,  -0.5,  0.2]
        - [-0.002, -0.0115, -0.9, -2.1]
        - [-0.011,  0.001,  -2.0, -2.0]
tracked:
  - {label: obstacle_1, model: obstacle_1}
  - {label: obstacle_2, model: obstacle_2}
