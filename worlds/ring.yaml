# A ring corridor (issue 17's live loop closure, test/ros/slam_loop.test): 14 m x 8 m inside the walls, a 10 m x 4 m
# block in the middle, so the corridor around it is 2 m wide. Boxes on the outer walls give the scan matcher something
# to hold on to along the corridors (the 5 m lidar sees no end wall in their middle); they are spaced so that no two
# stretches of the corridor look alike within the loop-closure search window. DESIGN.md schema.
name: ring
bounds: [-7.0, -4.0, 7.0, 4.0]     # xmin ymin xmax ymax: outer walls along them
wall: {thickness: 0.1, height: 0.6}
obstacles:                          # static
  - {name: block, shape: box, x: 0.0, y: 0.0, yaw: 0.0, size: [10.0, 4.0, 0.8]}
  - {name: south0, shape: box, x: -4.0, y: -3.8, yaw: 0.0, size: [0.4, 0.3, 0.6]}
  - {name: south1, shape: box, x: -1.5, y: -3.8, yaw: 0.0, size: [0.4, 0.3, 0.6]}
  - {name: south2, shape: box, x: 1.0, y: -3.8, yaw: 0.0, size: [0.4, 0.3, 0.6]}
  - {name: south3, shape: box, x: 3.5, y: -3.8, yaw: 0.0, size: [0.4, 0.3, 0.6]}
  - {name: north0, shape: box, x: -2.8, y: 3.8, yaw: 0.0, size: [0.4, 0.3, 0.6]}
  - {name: north1, shape: box, x: -0.3, y: 3.8, yaw: 0.0, size: [0.4, 0.3, 0.6]}
  - {name: north2, shape: box, x: 2.2, y: 3.8, yaw: 0.0, size: [0.4, 0.3, 0.6]}
  - {name: north3, shape: box, x: 4.7, y: 3.8, yaw: 0.0, size: [0.4, 0.3, 0.6]}
  - {name: east0, shape: box, x: 6.85, y: -1.0, yaw: 0.0, size: [0.3, 0.4, 0.6]}
  - {name: east1, shape: box, x: 6.85, y: 1.5, yaw: 0.0, size: [0.3, 0.4, 0.6]}
  - {name: west0, shape: box, x: -6.85, y: 1.0, yaw: 0.0, size: [0.3, 0.4, 0.6]}
  - {name: west1, shape: box, x: -6.85, y: -1.5, yaw: 0.0, size: [0.3, 0.4, 0.6]}
table: {x: 0.0, y: 3.75, yaw: 0.0, size: [0.8, 0.4, 0.35]}   # in the north corridor, against the wall
block: {size: 0.05, mass: 0.05, color: [0, 200, 0]}
robot_start: {x: [-6.2, -5.8], y: [-3.2, -2.8], yaw: [-0.1, 0.1]}  # the south-west corner, facing east
block_region: {x: [5.5, 6.5], y: [-3.5, -2.5], yaw: [-0.785, 0.785]}
dropoff: {x: 0.0, y: 3.65, tolerance: 0.15}
