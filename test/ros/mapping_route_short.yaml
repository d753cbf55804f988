# route_driver: a short route for test/ros/mapping_save.test (world = map frame), from the default start
# (-2.7, -2.0): north along the west part of scene1, 1.8 m.
frame: map
waypoints:
  - [-2.6, -0.2]
max_linear: 0.25
