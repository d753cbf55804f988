# route_driver: a mapping route through scene1 (world = map frame), from the default start (-2.7, -2.0), 19 m.
# Keeps >= 0.3 m from every obstacle and clear of the block region (x 0..1.2, y -0.6..0.2).
frame: map
waypoints:
  - [-2.6, -0.2]
  - [-0.6, -0.2]
  - [-0.6, 0.5]
  - [2.6, 0.5]
  - [3.3, -0.9]
  - [3.3, 0.6]
  - [-0.6, 0.5]
  - [-0.6, -0.2]
  - [-2.6, -0.2]
  - [-2.7, -2.0]
max_linear: 0.25
