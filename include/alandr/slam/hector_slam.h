// SPDX-License-Identifier: BSD-3-Clause
// Hector-style SLAM processor (Kohlbrecher et al., SSRR 2011; hector_mapping's HectorSlamProcessor), ROS-free.
// Per scan: (1) predict the pose from the odometry motion since the last scan (or keep the last pose without
// odometry); (2) match the scan coarse to fine against the multi-resolution map, seeded by the prediction; (3) accept
// the match unless it is degenerate or corrects the prediction by more than the configured limits, in which case the
// prediction is kept (fall back to odometry) and the map is not updated; (4) update the map when the pose moved more
// than map_update_distance_thresh / map_update_angle_thresh since the last map update (always for the first scan),
// growing the map when end points come near its edge. Time jumping backwards by more than time_jump_reset_s (a
// looping bag) resets the map and the pose. Results are returned, never printed.
// With submap_scans > 0 the map is a sequence of bounded submaps instead of one ever-growing grid (Hess et al., ICRA
// 2016, sec. IV, cartographer's two active submaps): a new submap starts every submap_scans map updates, each
// receives 2 * submap_scans of them, so two are active at a time and matching runs against the older one, which
// always holds at least submap_scans updates. A full submap is handed out once in the result (finished_submap), with
// its finest level only, cropped to its known cells (MultiResMap::keepFinestOnly), and the front end forgets it: its
// cost per scan no longer depends on how far the robot has gone.
// With map_update_thread step (4) runs in a thread of its own: update() returns once the pose is known, and the next
// update() (or map(), waitForMapUpdate()) first waits for the integration, so the poses are the same as without it.
#ifndef ALANDR_SLAM_HECTOR_SLAM_H
#define ALANDR_SLAM_HECTOR_SLAM_H

#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "alandr/slam/multi_res_map.h"
#include "alandr/slam/scan_filter.h"
#include "alandr/slam/scan_matcher.h"

namespace alandr
{
namespace slam
{
/// Parameters, named as hector_mapping's where hector has them. The node and slam_bench read the same names.
struct SlamParams
{
  // Map (hector names)
  double map_resolution = 0.05;             ///< m per cell of the finest level
  int map_size = 2048;                      ///< cells per side of the initial map (hector: 1024)
  double map_start_x = 0.5;                 ///< where the start pose lies in the map, as a fraction of its width
  double map_start_y = 0.5;                 ///< ... and of its height
  int map_multi_res_levels = 3;             ///< pyramid levels, each half the resolution of the one below
  double update_factor_free = 0.4;          ///< hector's default
  double update_factor_occupied = 0.9;      ///< hector's default
  double map_free_margin_m = 0.0;           ///< a hit's ray is marked free up to this short of its end point
  double map_update_distance_thresh = 0.4;  ///< m of travel between map updates
  double map_update_angle_thresh = 0.9;     ///< rad of rotation between map updates
  // Scan (hector names)
  double laser_min_dist = 0.4;   ///< m
  double laser_max_dist = 20.0;  ///< m (hector: 30; far points of sparse real logs are noise, not help)
  // Extras (not in hector)
  double logodds_clamp = 10.0;  ///< |log-odds| limit of a cell
  /// Levels l >= this match on the smoothed occupied field (OccupancyGridParams::smooth_match_field), finer ones on
  /// the raw probability as hector does; 0 = all smoothed, >= map_multi_res_levels = plain hector.
  int match_smoothed_from_level = 1;
  std::vector<int> match_iterations = {6, 4, 4};  ///< Gauss-Newton steps per level, finest first (hector: 5, 3, 3)
  bool use_odometry_prior = true;                 ///< seed the match with the odometry motion since the last scan
  double huber_delta = 1.0;                       ///< residual above which points are down-weighted (>= 1: off)
  double prior_weight_trans = 30.0;  ///< pull of the match towards the odometry prediction, per m^2 (0: off)
  double prior_weight_rot = 0.0;     ///< ... per rad^2
  /// When the odometry moved less than prior_still_trans_m since the last scan (standing, or turning on the spot),
  /// its translation is all but exact: this weight (per m^2) replaces prior_weight_trans, so a narrow or degenerate
  /// view cannot slide the pose sideways (0: off, prior_weight_trans throughout).
  double prior_weight_trans_still = 0.0;
  double prior_still_trans_m = 0.002;      ///< m of odometry translation per scan below which the robot counts as still
  double match_max_correction_m = 1.0;     ///< a match moving the prediction farther is rejected (fallback to odometry)
  double match_max_correction_rad = 0.25;  ///< ... or rotating it more
  /// ... plus this much per rad of odometry rotation since the last scan: the odometry's heading error grows with
  /// the turn, and sparse scans (a turn of 30-60 deg between two) must not have their right match rejected.
  double match_max_correction_rad_per_rad = 0.5;
  double match_min_score = 0.0;         ///< a match with a lower mean map value is rejected
  double match_rotation_search = 0.18;  ///< rad: also try heading seeds up to +- this on the coarsest level (0: off)
  double match_rotation_search_step = 0.087;   ///< rad between those seeds
  double match_rotation_search_margin = 0.02;  ///< score a seed must gain over the odometry seed
  /// A match scoring more than this (mean map value) below the prediction on the finest level is matched again there
  /// from the prediction and the better one kept, or the prediction itself when both end more than this below it
  /// (MultiResMap::match); < 0: no check (hector)
  double match_seed_check_margin = 0.02;
  int match_min_points = 10;       ///< fewer usable scan points: no matching, prediction kept
  bool map_grow = true;            ///< grow the map when end points come within map_edge_margin of its edge
  double map_edge_margin = 1.0;    ///< m
  double time_jump_reset_s = 3.0;  ///< time stepping back by more than this resets SLAM
  // Submaps (not in hector)
  int submap_scans = 0;   ///< map updates between submap starts (each submap gets twice this); 0 = one map (hector)
  int submap_size = 512;  ///< cells per side of a new submap, centred on the robot (it grows as the map does)
  /// Integrate scans into the map(s), and make new submaps' grids, in a thread of their own (see the file comment)
  bool map_update_thread = false;
  // Back end (graph_slam.h, not in hector): loop closure and the pose graph; needs submap_scans > 0
  bool loop_closure = true;              ///< search finished submaps for loop closures
  int loop_search_every = 3;             ///< graph nodes between two searches (1: every node)
  double loop_search_distance_m = 4.0;   ///< finished submaps with a scan taken this close to the node are searched
  double loop_linear_window_m = 2.0;     ///< search window +- this in x and y around the node's optimised pose
  double loop_angular_window_rad = 0.7;  ///< ... and +- this in heading
  /// The windows grow with the travel since the last closure, as the drift does: the linear one by this many m per m
  /// (0: fixed windows), the heading one in proportion, loop_search_distance_m by as much as the linear one
  double loop_window_growth_per_m = 0.05;
  double loop_window_max_scale = 2.0;  ///< ... up to this times the base windows
  double loop_min_score = 0.55;        ///< mean cell probability a closure must reach
  double loop_point_spacing_m = 0.2;   ///< the search scores the scan thinned to points this far apart (0: all)
  /// A submap whose last search closed no loop is searched again once the node is this far from where that search
  /// was made, or has turned by loop_retry_angle_rad from it (0: always)
  double loop_retry_distance_m = 1.5;
  double loop_retry_angle_rad = 0.5;
  /// A closure's match must fix both directions of translation: the smaller eigenvalue of its Hessian's translation
  /// block at least this fraction of the larger (a corridor's two walls fix only one)
  double loop_min_eigen_ratio = 0.05;
  double loop_sigma_m = 0.05;      ///< standard deviation given to a closure's translation
  double loop_sigma_rad = 0.02;    ///< ... and to its rotation
  double loop_huber_scale = 1.0;   ///< closures' Huber loss, in standard deviations
  double loop_max_chi2 = 16.0;     ///< a closure whose chi2 ends an optimisation above this is switched off
  double local_sigma_m = 0.02;     ///< standard deviation of the front end's edges (translation)
  double local_sigma_rad = 0.005;  ///< ... (rotation)
  int optimize_every = 20;         ///< graph nodes between optimisations (0: only at finish)
  /// composeMap moves a finished submap only when some point of it is this many cells off its optimised pose
  double map_compose_tolerance_cells = 0.25;
  Pose2D initial_pose;  ///< start pose of base_link in the map (x, y, yaw); map = world if known

  /// Throws std::invalid_argument naming the parameter and value when a value is unusable.
  void validate() const;
};

struct ScanInput
{
  double stamp = 0.0;                        ///< s
  std::vector<Eigen::Vector2d> points_base;  ///< filtered end points in the base frame (see filterScan)
  Pose2D laser_in_base;                      ///< for the free-space rays
  bool has_odom = false;                     ///< odom_pose valid
  Pose2D odom_pose;                          ///< base_link in odom at stamp
};

enum class UpdateStatus
{
  FIRST_SCAN,      ///< map initialised from this scan
  MATCHED,         ///< matched and accepted
  REJECTED_MATCH,  ///< match rejected, prediction kept
  TOO_FEW_POINTS,  ///< not matched, prediction kept
  PAUSED,          ///< mapping paused: matched against the frozen map, no map update
  RESET_TIME_JUMP  ///< time jumped back: map and pose reset, this scan starts the new map
};

/// One submap of the front end: a multi-resolution map in the SLAM (local) frame, axis-aligned, and the pose its frame
/// has in that frame (at the robot's position when it was started, heading 0, so that the map stays axis-aligned in
/// its own frame): a point p of the map is at p - origin in the submap's frame.
struct Submap
{
  int id = 0;                        ///< 0, 1, ... since the last reset
  Pose2D origin;                     ///< of the submap's frame, in the SLAM frame
  std::shared_ptr<MultiResMap> map;  ///< cells in SLAM-frame coordinates
  int updates = 0;                   ///< scans integrated
};

struct SlamUpdateResult
{
  UpdateStatus status = UpdateStatus::FIRST_SCAN;
  Pose2D pose;                                               ///< base_link in map after this scan
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();  ///< of pose (x, y, theta)
  Pose2D prediction;                                         ///< seed used for matching
  MatchResult match;                                         ///< finest-level result (when matched)
  bool map_updated = false;
  /// The matched map's limits, and the growth / edge event of its update: this scan's, or with map_update_thread the
  /// previous update's (integrated in the thread, reported with the next result)
  MapExtentEvent extent;
  std::string message;                            ///< human-readable note for the caller's log, or empty
  std::vector<int> inserted_into;                 ///< ids of the submaps this scan updated (map_updated)
  std::shared_ptr<const Submap> finished_submap;  ///< a submap this update filled (submap_scans > 0), else null
};

const char* toString(UpdateStatus status);

class HectorSlam
{
public:
  /// Throws std::invalid_argument (from SlamParams::validate) on bad parameters.
  explicit HectorSlam(const SlamParams& params);
  ~HectorSlam();

  HectorSlam(const HectorSlam&) = delete;
  HectorSlam& operator=(const HectorSlam&) = delete;

  SlamUpdateResult update(const ScanInput& scan);

  /// Clears the map; the next scan starts a new map at 'pose' (initial_pose when omitted).
  void reset();
  void reset(const Pose2D& pose);
  /// While paused scans are still matched (the pose is tracked) but the map is frozen.
  void setPaused(bool paused)
  {
    paused_ = paused;
  }
  bool paused() const
  {
    return paused_;
  }

  const Pose2D& pose() const
  {
    return pose_;
  }
  const Eigen::Matrix3d& covariance() const
  {
    return covariance_;
  }
  /// The map scans are matched against (with submaps: the older active submap), once the pending update is in.
  const MultiResMap& map() const
  {
    waitForMapUpdate();
    return *active_.front()->map;
  }
  /// Returns once the last scan is integrated into the maps (at once without map_update_thread). Needed before
  /// reading a submap's map other than through map(): until then the update thread may be writing it.
  void waitForMapUpdate() const;
  /// CPU time the map update thread has spent (ms; 0 without map_update_thread); read after waitForMapUpdate().
  double mapUpdateThreadCpuMs() const
  {
    return update_thread_cpu_ms_;
  }
  /// Map updates that grew the matched map since construction; read after waitForMapUpdate().
  int mapGrowths() const
  {
    return map_growths_;
  }
  /// The active submaps, oldest first (one when submap_scans is 0). Their ids, origins and update counts are current;
  /// their maps only after waitForMapUpdate().
  const std::deque<std::shared_ptr<Submap>>& activeSubmaps() const
  {
    return active_;
  }
  const SlamParams& params() const
  {
    return params_;
  }
  /// Number of map updates since the last reset.
  int mapUpdates() const
  {
    return map_updates_;
  }

private:
  /// The odometry's prediction for a scan, and what it says about the motion since the last scan.
  struct Prediction
  {
    Pose2D pose;
    bool still = false;      ///< the odometry reports no translation since the last scan
    double odom_turn = 0.0;  ///< |rotation| the odometry reports since the last scan (rad)
  };

  grid::MapLimits initialLimits(const Pose2D& start, int size, double start_x, double start_y) const;
  void resetOnTimeJump(const ScanInput& scan, SlamUpdateResult& r);
  Prediction predict(const ScanInput& scan);
  /// Sets pose_ from the match (or the prediction when there is none or it is refused); false: no map update.
  bool correct(const ScanInput& scan, const Prediction& prediction, SlamUpdateResult& r);
  /// One scan's integration into the active submaps, and the grid of a submap it starts.
  struct MapUpdate
  {
    std::vector<Eigen::Vector2d> points_base;  ///< the scan's copy, for the update thread only
    Pose2D pose;
    Pose2D laser;
    std::vector<std::shared_ptr<Submap>> into;  ///< the matched submap first
    std::optional<grid::MapLimits> new_map;     ///< limits of into.back()'s grid, which is made first
    bool finishes_front = false;                ///< into.front() is then finished: keep its finest level, cropped
    MapExtentEvent extent;                      ///< of into.front(), once integrated
  };
  void updateMap(const ScanInput& scan, bool match_accepted, SlamUpdateResult& r);
  /// Appends a new active submap centred on 'centre' (limits as initialLimits for a map of 'size'); its grid is made
  /// at once or, with 'update', by that update.
  void startSubmap(const Pose2D& centre, int size, MapUpdate* update = nullptr);
  std::shared_ptr<MultiResMap> makeMap(const grid::MapLimits& limits) const;
  /// Integrates the scan (and counts a growth of the matched map); in the update thread with map_update_thread.
  void integrate(MapUpdate& update, const std::vector<Eigen::Vector2d>& points_base);
  /// Takes the completed update's extent into r, with its message; call after waitForMapUpdate().
  void report(const MapExtentEvent& extent, SlamUpdateResult& r);
  void updateThread();

  SlamParams params_;
  ScanMatcher matcher_;
  ScanMatcher still_matcher_;  ///< matcher_ with prior_weight_trans_still (odometry says: no translation)
  std::deque<std::shared_ptr<Submap>> active_;
  int next_submap_id_ = 0;
  Pose2D pose_;
  Pose2D reset_pose_;
  Eigen::Matrix3d covariance_ = Eigen::Matrix3d::Identity();
  Pose2D last_map_update_pose_;
  bool have_scan_ = false;
  bool have_odom_ = false;
  Pose2D last_odom_;
  double last_stamp_ = 0.0;
  bool paused_ = false;
  int map_updates_ = 0;
  int map_growths_ = 0;
  // map_update_thread: pending_ is handed to the thread and read back once done (guarded by update_mutex_, as are
  // map_growths_ and update_thread_cpu_ms_ while the thread works)
  mutable std::mutex update_mutex_;
  mutable std::condition_variable update_cv_;
  std::optional<MapUpdate> pending_;
  bool pending_done_ = false;
  bool stop_ = false;
  double update_thread_cpu_ms_ = 0.0;
  std::thread update_thread_;
};
}  // namespace slam
}  // namespace alandr

#endif  // ALANDR_SLAM_HECTOR_SLAM_H
