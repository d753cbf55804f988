# task_node parameters (loaded by launch/deliver.launch). Defaults live in alandr.nodes.task_node.TaskNodeParams,
# alandr.task.delivery.DeliveryParams and alandr.task.approach.ApproachParams; this file repeats only what a user
# is likely to change. Times are s of sim time.

# Mission (DeliveryParams)
init_timeout_s: 120.0
travel_timeout_s: 300.0
grasp_timeout_s: 180.0
release_timeout_s: 90.0
min_map_coverage: 0.6        # known fraction around the block region below which Initialise turns on the spot
travel_attempts: 4
grasp_attempts: 3

# Approach poses (ApproachParams, TaskNodeParams)
footprint_margin_m: 0.03     # m, approach poses this clear of mapped obstacles (known free cells)
search_step_m: 0.15          # m, LOOK grid spacing when no blob is seen
search_rings: 1

# SurveyBlock (TaskNodeParams.survey, alandr.task.survey.SurveyParams as ~survey_<field>)
survey: true                 # oblique camera looks from outside the block region before any approach to it
survey_region_margin_m: 0.10 # m, survey stops keep the robot this clear of the block region
keep_out_margin_m: 0.05      # m, the drives between survey stops keep the robot's circle off the region grown by this
block_keep_out_m: 0.0        # m, the drive to a seen block's approach keeps off its square grown by this (< 0: not)
survey_min_area_px: 60.0     # block top face must cover this many px where a look counts as seeing it
place_steps: 4               # Release: the drop-off point first, then 4 steps towards the shifted place point

# Watchdog (TaskNodeParams): a lost server, suction signal or tf link ends the delivery in any state
tf_stale_timeout_s: 10.0     # s, a link of map <- base_link not updated for this long is lost (<= 0: only its
                             # publisher's /tf connection dropping counts; a killed publisher is lost at once).
                             # slam_node's map -> odom lagged 3.4 s once on a loaded machine: keep a margin
server_silence_s: 60.0       # s, an action server whose status stays silent this long is gone (a killed one's
                             # connections drop at once)
