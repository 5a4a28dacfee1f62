# Seed 004's complex world: a household-like room, furniture as boxes, and one moving obstacle. The paper gives no
# dimensions; chosen (README, "The worlds"): a 6 x 6 m room (5.7 x 5.7 m free, one room a little larger than the
# simple world so that furniture of common sizes leaves corridors), eight pieces of furniture against the walls or
# free-standing (sizes of common furniture, all taller than the LDS plane so the scan sees them), and a 0.4 x 0.4 x
# 0.5 m box (a walking person or a pushed cart) shuttling along x between (-0.4, -0.75) and ~(0.95, -0.75) at
# 0.1 m/s (the reference waypoint loop: 0.01 m per 0.1 s of sim time), tracked so that step files carry it. The
# robot starts at the origin, 0.55 m from the box's path. Training goals: goals_seed004_complex_train.txt; test
# goals: goals_seed004_complex.txt.
name: seed004_complex
robot:
  model: burger
  pose: {x: 0.0, y: 0.0, yaw: 0.0}
models:
  - name: ground_plane
    static: true
  - name: walls
    static: true
    shapes:
      - {name: north, type: box, size: [6.0, 0.15, 0.5], pos: [0.0, 2.925, 0.25], color: [0.6, 0.45, 0.3, 1]}
      - {name: south, type: box, size: [6.0, 0.15, 0.5], pos: [0.0, -2.925, 0.25], color: [0.6, 0.45, 0.3, 1]}
      - {name: west, type: box, size: [6.0, 0.15, 0.5], pos: [-2.925, 0.0, 0.25], yaw_deg: 90, color: [0.6, 0.45, 0.3, 1]}
      - {name: east, type: box, size: [6.0, 0.15, 0.5], pos: [2.925, 0.0, 0.25], yaw_deg: 90, color: [0.6, 0.45, 0.3, 1]}
  - name: furniture
    static: true
    shapes:   # x, y extents in the comments; the free floor is |x|, |y| < 2.85
      - {name: bed, type: box, size: [1.6, 2.0, 0.5], pos: [2.0, 1.8, 0.25], color: [0.45, 0.55, 0.75, 1]}            # x 1.2..2.8, y 0.8..2.8
      - {name: wardrobe, type: box, size: [1.2, 0.6, 1.8], pos: [-0.2, 2.5, 0.9], color: [0.5, 0.35, 0.2, 1]}         # x -0.8..0.4, y 2.2..2.8
      - {name: bookshelf, type: box, size: [0.35, 1.0, 1.8], pos: [-2.625, 1.9, 0.9], color: [0.5, 0.35, 0.2, 1]}     # x -2.8..-2.45, y 1.4..2.4
      - {name: sofa, type: box, size: [0.9, 2.0, 0.8], pos: [-2.35, -0.2, 0.4], color: [0.35, 0.45, 0.35, 1]}         # x -2.8..-1.9, y -1.2..0.8
      - {name: coffee_table, type: box, size: [0.5, 1.0, 0.45], pos: [-1.2, -0.2, 0.225], color: [0.6, 0.5, 0.35, 1]} # x -1.45..-0.95, y -0.7..0.3
      - {name: dining_table, type: box, size: [1.4, 0.8, 0.75], pos: [1.0, -1.7, 0.375], color: [0.6, 0.5, 0.35, 1]}  # x 0.3..1.7, y -2.1..-1.3
      - {name: kitchen_counter, type: box, size: [2.0, 0.6, 0.9], pos: [-1.6, -2.5, 0.45], color: [0.7, 0.7, 0.7, 1]} # x -2.6..-0.6, y -2.8..-2.2
      - {name: tv_stand, type: box, size: [0.4, 1.2, 0.6], pos: [2.6, -0.7, 0.3], color: [0.3, 0.3, 0.3, 1]}          # x 2.4..2.8, y -1.3..-0.1
  - name: mover
    pose: {x: -0.4, y: -0.75}
    shapes:
      - {name: box, type: box, size: [0.4, 0.4, 0.5], pos: [0.0, 0.0, 0.25], color: [0.8, 0.2, 0.2, 1]}
    motion:
      type: waypoints
      period: 0.1          # s of sim time per step
      tolerance: 0.05
      start: [-0.4, -0.75]
      steps:               # [dx, dy] per step, then the target [x, y] that ends the state: east, then back west
        - [ 0.01, 0.0,  1.0, -0.75]
        - [-0.01, 0.0, -0.4, -0.75]
tracked:
  - {label: mover, model: mover}    # its one box (plan radius: the half diagonal, 0.283 m)
