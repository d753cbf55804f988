# The report's Scene #1 as an 8 m x 6 m room (DESIGN.md schema). Metres, radians, world frame, z up.
# The sofa blocks the straight way from the start (south-west) to the block region (centre); the cabinet blocks
# the straight way from the block region to the table (south-east). Every passage the robot needs is >= 1.0 m wide;
# the table's north edge (drop-off side) and the block region have >= 0.8 m of free floor around them.
name: scene1
bounds: [-4.0, -3.0, 4.0, 3.0]     # xmin ymin xmax ymax: outer walls along them
wall: {thickness: 0.1, height: 0.6}
obstacles:                          # static
  - {name: sofa, shape: box, x: -1.3, y: -1.85, yaw: 0.0, size: [0.8, 2.1, 0.7]}         # to 0.1 m of the south wall
  - {name: plant, shape: cylinder, x: -1.5, y: 0.5, radius: 0.2, height: 0.8}
  - {name: bookshelf, shape: box, x: 1.0, y: 1.2, yaw: 0.3, size: [0.8, 0.4, 0.7]}
  - {name: cabinet, shape: box, x: 1.9, y: -1.0, yaw: 0.0, size: [0.4, 1.0, 0.8]}
  - {name: desk, shape: box, x: -3.0, y: 2.4, yaw: 0.0, size: [1.2, 0.6, 0.75]}
  - {name: stool, shape: cylinder, x: -0.3, y: 1.8, radius: 0.25, height: 0.45}
  - {name: armchair, shape: box, x: 3.2, y: 2.2, yaw: -0.4, size: [0.7, 0.7, 0.8]}
  - {name: pillar, shape: cylinder, x: 0.6, y: -2.2, radius: 0.15, height: 1.0}
table: {x: 2.8, y: -2.0, yaw: 0.0, size: [0.8, 0.6, 0.35]}   # drop-off surface, static
block: {size: 0.05, mass: 0.05, color: [0, 200, 0]}
robot_start: {x: [-3.2, -2.2], y: [-2.4, -1.6], yaw: [-3.14159, 3.14159]}  # uniform ranges
block_region: {x: [0.0, 1.2], y: [-0.6, 0.2], yaw: [-0.785, 0.785]}
dropoff: {x: 2.8, y: -1.85, tolerance: 0.15}  # on the table top, 0.15 m inside its north edge
