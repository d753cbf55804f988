# arm_node parameters (loaded by launch/arm.launch). Defaults live in alandr.nodes.arm_node.ArmNodeParams and
# alandr.arm.sequence.SequenceParams; this file repeats only what a user is likely to change.

# Goals
timeout: 60.0               # s of sim time per goal (a goal's own timeout > 0 overrides it)
settle_timeout: 2.0         # s after a trajectory's end for the joints to settle
locate_timeout: 5.0         # s (wall) to wait for blob/locate

# Motion
speed_scale: 1.0            # of the joint velocity limits (config/ur3.yaml), free moves
descend_speed_scale: 0.25   # straight-line descents and lifts
press: 0.002                # m the cup goes below the expected top face
suction_timeout: 1.0        # s for the suction sensor to confirm a grasp or a release
place_clearance: 0.01       # m, block bottom above the place point at release

# SURVEY goals (oblique look)
survey_radius: 0.2          # m, camera out from joint 1's axis towards the aim point
survey_height: 0.4          # m, camera above the UR3 base (0.64 m above the floor)
