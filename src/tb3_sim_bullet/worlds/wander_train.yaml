# Seed 003's training world ("Autonomous Wandering of Mobile Robot using Deep Q Learning"): a Waffle Pi at the origin
# in a walled room with "square and cylindrical blocks ... randomly placed" whose "size ... is varied". The paper gives
# no dimensions or counts; chosen here (README, "The worlds"): the stage-4 plaza's 5 x 5 m room (4.7 x 4.7 m free),
# 6 square boxes (side 0.2-0.5 m, any yaw) and 6 cylinders (diameter 0.2-0.5 m), 0.5 m tall, placed by the
# `generate` block from seed 3: >= 0.6 m free around the spawn point and >= 0.45 m between blocks and from a block
# to a wall, so the Waffle Pi (0.281 x 0.306 m) passes everywhere. Another layout: world:=wander_train:seed=N.
name: wander_train
robot:
  model: waffle_pi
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
generate:                # expanded by the loader into the static model `blocks` (after the walls)
  seed: 3
  model: blocks
  area: {x: [-2.35, 2.35], y: [-2.35, 2.35]}   # the floor inside the walls' inner faces
  height: 0.5
  boxes: {count: 6, size: [0.2, 0.5]}          # side of a square block
  cylinders: {count: 6, size: [0.2, 0.5]}      # diameter
  gap: 0.45              # between any two blocks and from a block to the area's edge
  spawn_clearance: 0.6   # from the robot's spawn point to any block
  max_tries: 200         # candidate centres per block; a block without a place starts a new layout
  max_layouts: 50        # layouts tried before the loader gives up (an error, never an endless loop)
tracked: []
