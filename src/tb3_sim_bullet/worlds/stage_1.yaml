# Stage 1: the square arena (Gazebo model turtlebot3_square), 4 x 4 m outside, 3.7 x 3.7 m free inside. Empty.
name: stage_1
robot:
  name: turtlebot3_burger
  model: burger
  pose: {x: 0.0, y: 0.0, yaw: 0.0}
models:
  - name: ground_plane   # listed so that model_states holds the same names as Gazebo's; the robot moves in the plane
    static: true
  - name: turtlebot3_square
    static: true
    shapes:
      - {name: Wall_0, type: box, size: [4.0, 0.15, 0.5], pos: [0.0, 1.925, 0.25], color: [0.6, 0.45, 0.3, 1]}
      - {name: Wall_2, type: box, size: [4.0, 0.15, 0.5], pos: [-1.925, 0.0, 0.25], yaw_deg: -90, color: [0.6, 0.45, 0.3, 1]}
      - {name: Wall_3, type: box, size: [4.0, 0.15, 0.5], pos: [0.0, -1.925, 0.25], color: [0.6, 0.45, 0.3, 1]}
      - {name: Wall_4, type: box, size: [4.0, 0.15, 0.5], pos: [1.925, 0.0, 0.25], yaw_deg: 90, color: [0.6, 0.45, 0.3, 1]}
tracked: []
