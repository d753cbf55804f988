# route_driver: one lap of worlds/ring.yaml's corridor (world = map frame) from the start (-6, -3), anticlockwise,
# and 4.9 m of the first corridor again, where the loop closes. 40.6 m.
frame: map
waypoints:
  - [5.9, -3.0]
  - [5.9, 3.0]
  - [-5.9, 3.0]
  - [-5.9, -3.0]
  - [-1.0, -3.0]
max_linear: 0.25
