# Seed 003's unseen test world, shaped like ROBOTIS' turtlebot3_world (turtlebot3_gazebo/models/turtlebot3_world):
# its 3 x 3 grid of pillars (r 0.15, 0.5 m tall, 1.1 m apart, centred on the origin, as in its model.sdf) inside a
# hexagonal arena. Gazebo's outer wall is a mesh (wall.dae); here it is six 0.15 m wall boxes whose inner faces
# form a regular hexagon 4.2 m across flats (2.1 m from the centre; vertices on the x axis, 4.85 m apart), the
# corners closed by letting each box run 2.6 m. The four small hexagons ROBOTIS places outside the wall are left out
# (the robot cannot reach them). Spawn: ROBOTIS' turtlebot3_world.launch uses (-2.0, -0.5), which lies in this
# smaller hexagon's wall; (-1.65, -0.5) keeps its row and heading (facing +x, through the gap between the pillars at
# (-1.1, 0) and (-1.1, -1.1)). Unlike wander_train: no boxes, a fixed layout, a different room.
name: wander_test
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
tracked: []
