# localizer_node parameters (loaded by launch/localization.launch), amcl's names. Defaults are those of
# alandr::localization::LocalizerParams (amcl's own defaults); this file sets what the simulated robot needs: a
# 10 Hz Hokuyo with ~1 cm noise and wheel odometry that slips little. Frames and the initial pose are launch args.

# Filter
min_particles: 300
max_particles: 10000         # global localisation: twice amcl's default (scene1 has near-symmetric corners)
kld_err: 0.01
kld_z: 0.99
update_min_d: 0.05           # m of travel between filter updates
update_min_a: 0.05           # rad of rotation between filter updates
resample_interval: 1
resample_min_ess: 0.0        # not in amcl: resample only below this fraction of effective particles (0: off)
recovery_alpha_slow: 0.001   # > 0 with recovery_alpha_fast: random particles when the fit drops (kidnapping)
recovery_alpha_fast: 0.1
recovery_min_fraction: 0.3   # not in amcl: dead band of the random fraction; the sim's fit dips far less than real logs'
transform_tolerance: 0.1     # s, map -> odom is stamped this far ahead
save_pose_rate: 0.5          # Hz, the estimate is written back to ~initial_pose_* / ~initial_cov_*

# Laser model
laser_model_type: likelihood_field_prob
laser_max_beams: 60
laser_z_hit: 0.9
laser_z_rand: 0.1
laser_sigma_hit: 0.1         # m, while tracking
laser_sigma_hit_max: 0.5     # m, not in amcl: annealing bound while the particles are spread (global localisation)
laser_likelihood_max_dist: 2.0   # m
laser_min_range: -1.0        # m, <= 0: the scan's range_min
laser_max_range: -1.0        # m, <= 0: the scan's range_max
laser_likelihood_interpolate: true   # not in amcl: bilinear lookup between cell centres
laser_outlier_drop: 0.0      # not in amcl: ride through scans whose best fit drops this far per beam (0: off; logs: 1.5)
laser_outlier_max_scans: 10  # not in amcl: at most this many such scans in a row, then they are believed

# Odometry model (sample_motion_model_odometry)
odom_model_type: diff
odom_alpha1: 0.1             # rotation noise from rotation
odom_alpha2: 0.05            # rotation noise from translation
odom_alpha3: 0.05            # translation noise from translation
odom_alpha4: 0.05            # translation noise from rotation
odom_outlier_fraction: 0.0   # not in amcl: share of particles placed anywhere near the odometry's move (0: off; logs: 0.05)
odom_outlier_radius_gain: 2.0  # not in amcl: their disc's radius per m of reported translation (at least 0.05 m)
