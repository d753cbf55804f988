# planner_node parameters (loaded by launch/navigate.launch). The defaults live in alandr.planning
# (CostmapParams, PlannerParams, DockingParams) and alandr.nodes.planner_node.PlannerNodeParams;
# test/python/test_planning_config.py keeps this file equal to them.

# Frames
global_frame: map             # the frame of /map; plans are published in it
robot_frame: base_link

# Costmap (robot_radius_m unset = the circumscribed radius of config/robot.yaml's footprint)
inflation_radius_m: 0.8       # m from an obstacle where the cost reaches zero
cost_scaling_factor: 6.0      # 1/m, exponential decay beyond the robot radius
occupied_threshold: 65        # map value (0..100) from which a cell is an obstacle
allow_unknown: false          # plan through unknown (-1) cells

# A* and post-processing
cost_weight: 3.0              # weight of the inflation cost against path length
waypoint_spacing_m: 0.25      # maximum spacing of the published waypoints
goal_tolerance_m: 0.0         # > 0: plan to the nearest reachable free cell within this of a bad goal
simplify: true                # clearance-keeping line-of-sight shortcuts
search_margin_m: 1.0          # m: A* searches the known cells, start and goal grown by this first (< 0: the whole map)

# Docking (make_docking_plan)
docking_margin_m: 0.03        # clearance kept around the footprint and the arm's transit envelope
docking_step_m: 0.02          # pose spacing of the footprint check along the final stretch
docking_yaw_step_rad: 0.05    # yaw spacing of the final turn check
docking_max_approach_m: 1.5   # longest straight final stretch
docking_heading_step_rad: 0.2617993877991494   # pi/12, candidate approach headings

# Behaviour
follow: true                  # send plans for move_base_simple/goal to the follow_path action
replan: true                  # replan when a map update puts newly occupied cells on the executing path
replan_brake_m: 1.0           # m: while it replans, the robot stops when the blockage is this (+ the lead) ahead ...
replan_stop_m: 0.15           # m: ... within this far along the plan (or before the blockage), where the replan starts
replan_lead_m: 0.5            # m: farther away, the replan starts this far on (or 1.25 x the last replan's drive)
publish_costmap: true         # publish the inflated costmap on ~costmap for rviz
tf_timeout_s: 1.0             # s to wait for a transform
