# An empty 10 m x 10 m room (DESIGN.md schema) for controller and odometry experiments; the table sits in a corner.
name: empty
bounds: [-5.0, -5.0, 5.0, 5.0]
wall: {thickness: 0.1, height: 0.6}
obstacles: []
table: {x: 4.0, y: -4.2, yaw: 0.0, size: [0.8, 0.6, 0.35]}
block: {size: 0.05, mass: 0.05, color: [0, 200, 0]}
robot_start: {x: [-1.0, 1.0], y: [-1.0, 1.0], yaw: [-3.14159, 3.14159]}
block_region: {x: [1.5, 3.0], y: [-1.0, 1.0], yaw: [-0.785, 0.785]}
dropoff: {x: 4.0, y: -4.05, tolerance: 0.15}
