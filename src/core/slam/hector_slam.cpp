// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/slam/hector_slam.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "alandr/common/param_check.h"
#include "alandr/common/thread_cpu.h"

namespace alandr
{
namespace slam
{
namespace
{
void require(bool ok, const std::string& name, double value, const std::string& rule)
{
  requireParam(ok, "slam parameter", name, value, rule);
}

void addMessage(SlamUpdateResult& r, const std::string& text)
{
  r.message += (r.message.empty() ? "" : "; ") + text;
}
}  // namespace

void SlamParams::validate() const
{
  require(map_resolution > 0.0 && std::isfinite(map_resolution), "map_resolution", map_resolution, "must be > 0");
  require(map_size >= 16 && map_size <= 65536, "map_size", map_size, "must be in [16, 65536]");
  require(map_start_x >= 0.0 && map_start_x <= 1.0, "map_start_x", map_start_x, "must be in [0, 1]");
  require(map_start_y >= 0.0 && map_start_y <= 1.0, "map_start_y", map_start_y, "must be in [0, 1]");
  require(map_multi_res_levels >= 1 && map_multi_res_levels <= 8, "map_multi_res_levels", map_multi_res_levels,
          "must be in [1, 8]");
  require(update_factor_free > 0.0 && update_factor_free < 0.5, "update_factor_free", update_factor_free,
          "must be in (0, 0.5)");
  require(update_factor_occupied > 0.5 && update_factor_occupied < 1.0, "update_factor_occupied",
          update_factor_occupied, "must be in (0.5, 1)");
  require(map_free_margin_m >= 0.0 && std::isfinite(map_free_margin_m), "map_free_margin_m", map_free_margin_m,
          "must be finite and >= 0");
  require(map_update_distance_thresh >= 0.0, "map_update_distance_thresh", map_update_distance_thresh, "must be >= 0");
  require(map_update_angle_thresh >= 0.0, "map_update_angle_thresh", map_update_angle_thresh, "must be >= 0");
  require(laser_min_dist >= 0.0, "laser_min_dist", laser_min_dist, "must be >= 0");
  require(laser_max_dist > laser_min_dist, "laser_max_dist", laser_max_dist, "must be > laser_min_dist");
  require(match_smoothed_from_level >= 0, "match_smoothed_from_level", match_smoothed_from_level, "must be >= 0");
  require(logodds_clamp > 0.0, "logodds_clamp", logodds_clamp, "must be > 0");
  require(!match_iterations.empty(), "match_iterations", 0, "needs at least one entry");
  for (int it : match_iterations)
  {
    require(it >= 0 && it <= 1000, "match_iterations", it, "entries must be in [0, 1000]");
  }
  require(huber_delta > 0.0, "huber_delta", huber_delta, "must be > 0");
  require(prior_weight_trans >= 0.0, "prior_weight_trans", prior_weight_trans, "must be >= 0");
  require(prior_weight_rot >= 0.0, "prior_weight_rot", prior_weight_rot, "must be >= 0");
  require(prior_weight_trans_still >= 0.0, "prior_weight_trans_still", prior_weight_trans_still, "must be >= 0");
  require(prior_still_trans_m >= 0.0, "prior_still_trans_m", prior_still_trans_m, "must be >= 0");
  require(match_max_correction_m > 0.0, "match_max_correction_m", match_max_correction_m, "must be > 0");
  require(match_max_correction_rad > 0.0, "match_max_correction_rad", match_max_correction_rad, "must be > 0");
  require(match_max_correction_rad_per_rad >= 0.0, "match_max_correction_rad_per_rad", match_max_correction_rad_per_rad,
          "must be >= 0");
  require(match_rotation_search >= 0.0, "match_rotation_search", match_rotation_search, "must be >= 0");
  require(match_rotation_search_step > 0.0, "match_rotation_search_step", match_rotation_search_step, "must be > 0");
  require(std::isfinite(match_seed_check_margin), "match_seed_check_margin", match_seed_check_margin,
          "must be finite (< 0: no check)");
  require(map_edge_margin >= 0.0, "map_edge_margin", map_edge_margin, "must be >= 0");
  require(time_jump_reset_s > 0.0, "time_jump_reset_s", time_jump_reset_s, "must be > 0");
  require(submap_scans >= 0, "submap_scans", submap_scans, "must be >= 0 (0: one map)");
  require(submap_size >= 16 && submap_size <= 65536, "submap_size", submap_size, "must be in [16, 65536]");
  require(loop_search_every >= 1, "loop_search_every", loop_search_every, "must be >= 1");
  require(loop_search_distance_m >= 0.0, "loop_search_distance_m", loop_search_distance_m, "must be >= 0");
  require(loop_linear_window_m >= 0.0, "loop_linear_window_m", loop_linear_window_m, "must be >= 0");
  require(loop_angular_window_rad >= 0.0 && loop_angular_window_rad <= M_PI, "loop_angular_window_rad",
          loop_angular_window_rad, "must be in [0, pi]");
  require(loop_window_growth_per_m >= 0.0, "loop_window_growth_per_m", loop_window_growth_per_m, "must be >= 0");
  require(loop_window_max_scale >= 1.0, "loop_window_max_scale", loop_window_max_scale, "must be >= 1");
  require(loop_min_score > 0.0 && loop_min_score <= 1.0, "loop_min_score", loop_min_score, "must be in (0, 1]");
  require(loop_point_spacing_m >= 0.0, "loop_point_spacing_m", loop_point_spacing_m, "must be >= 0");
  require(loop_retry_distance_m >= 0.0, "loop_retry_distance_m", loop_retry_distance_m, "must be >= 0");
  require(loop_retry_angle_rad >= 0.0, "loop_retry_angle_rad", loop_retry_angle_rad, "must be >= 0");
  require(loop_min_eigen_ratio >= 0.0 && loop_min_eigen_ratio <= 1.0, "loop_min_eigen_ratio", loop_min_eigen_ratio,
          "must be in [0, 1]");
  require(loop_sigma_m > 0.0, "loop_sigma_m", loop_sigma_m, "must be > 0");
  require(loop_sigma_rad > 0.0, "loop_sigma_rad", loop_sigma_rad, "must be > 0");
  require(loop_huber_scale > 0.0, "loop_huber_scale", loop_huber_scale, "must be > 0");
  require(loop_max_chi2 > 0.0, "loop_max_chi2", loop_max_chi2, "must be > 0");
  require(local_sigma_m > 0.0, "local_sigma_m", local_sigma_m, "must be > 0");
  require(local_sigma_rad > 0.0, "local_sigma_rad", local_sigma_rad, "must be > 0");
  require(optimize_every >= 0, "optimize_every", optimize_every, "must be >= 0 (0: only at the end)");
  require(map_compose_tolerance_cells >= 0.0, "map_compose_tolerance_cells", map_compose_tolerance_cells,
          "must be >= 0");
  require(std::isfinite(initial_pose.x) && std::isfinite(initial_pose.y) && std::isfinite(initial_pose.theta),
          "initial_pose", initial_pose.x, "must be finite");
}

const char* toString(UpdateStatus status)
{
  switch (status)
  {
    case UpdateStatus::FIRST_SCAN:
      return "first_scan";
    case UpdateStatus::MATCHED:
      return "matched";
    case UpdateStatus::REJECTED_MATCH:
      return "rejected_match";
    case UpdateStatus::TOO_FEW_POINTS:
      return "too_few_points";
    case UpdateStatus::PAUSED:
      return "paused";
    case UpdateStatus::RESET_TIME_JUMP:
      return "reset_time_jump";
  }
  return "unknown";
}

HectorSlam::HectorSlam(const SlamParams& params) : params_(params)
{
  params_.validate();
  ScanMatcherParams mp;
  mp.huber_delta = params_.huber_delta;
  mp.prior_weight_trans = params_.prior_weight_trans;
  mp.prior_weight_rot = params_.prior_weight_rot;
  matcher_ = ScanMatcher(mp);
  if (params_.prior_weight_trans_still > 0.0)
  {
    mp.prior_weight_trans = params_.prior_weight_trans_still;
  }
  still_matcher_ = ScanMatcher(mp);
  reset(params_.initial_pose);
  if (params_.map_update_thread)
  {
    update_thread_ = std::thread(&HectorSlam::updateThread, this);
  }
}

grid::MapLimits HectorSlam::initialLimits(const Pose2D& start, int size, double start_x, double start_y) const
{
  const double extent = size * params_.map_resolution;
  const double res = params_.map_resolution;
  // Cell centres on multiples of the resolution in the map frame: a wall at a "round" coordinate (designed worlds,
  // rooms measured in round units) then lies on a cell centre, not on a border where every hit of a straight wall
  // falls into the cell beyond it and biases the map by half a cell.
  auto snap = [res](double v) { return std::round(v / res) * res - 0.5 * res; };
  const Eigen::Vector2d origin(snap(start.x - start_x * extent), snap(start.y - start_y * extent));
  return grid::MapLimits(params_.map_resolution, origin, size, size);
}

std::shared_ptr<MultiResMap> HectorSlam::makeMap(const grid::MapLimits& limits) const
{
  grid::OccupancyGridParams gp;
  gp.update_factor_free = params_.update_factor_free;
  gp.update_factor_occupied = params_.update_factor_occupied;
  gp.logodds_clamp = params_.logodds_clamp;
  gp.free_margin_m = params_.map_free_margin_m;
  return std::make_shared<MultiResMap>(limits, params_.map_multi_res_levels, gp, params_.match_smoothed_from_level);
}

void HectorSlam::startSubmap(const Pose2D& centre, int size, MapUpdate* update)
{
  auto s = std::make_shared<Submap>();
  s->id = next_submap_id_++;
  s->origin = Pose2D(centre.x, centre.y, 0.0);
  const bool one_map = params_.submap_scans == 0;
  const grid::MapLimits limits =
      initialLimits(centre, size, one_map ? params_.map_start_x : 0.5, one_map ? params_.map_start_y : 0.5);
  if (update)
  {
    update->new_map = limits;  // a new grid is zeroed whole: with the update, off the scan's path
  }
  else
  {
    s->map = makeMap(limits);
  }
  active_.push_back(std::move(s));
}

void HectorSlam::reset()
{
  reset(params_.initial_pose);
}

void HectorSlam::reset(const Pose2D& pose)
{
  waitForMapUpdate();
  pending_.reset();
  active_.clear();
  next_submap_id_ = 0;
  startSubmap(pose, params_.submap_scans == 0 ? params_.map_size : params_.submap_size);
  pose_ = pose;
  reset_pose_ = pose;
  covariance_ = Eigen::Matrix3d::Identity() * 1e-6;
  have_scan_ = false;
  have_odom_ = false;
  map_updates_ = 0;
}

SlamUpdateResult HectorSlam::update(const ScanInput& scan)
{
  SlamUpdateResult r;
  waitForMapUpdate();
  r.extent.limits = map().finest().limits();
  if (pending_)
  {
    report(pending_->extent, r);  // the previous scan's update, done in the update thread
    pending_.reset();
  }
  resetOnTimeJump(scan, r);
  const Prediction prediction = predict(scan);
  r.prediction = prediction.pose;
  const bool match_accepted = correct(scan, prediction, r);
  updateMap(scan, match_accepted, r);
  have_scan_ = true;
  r.pose = pose_;
  r.covariance = covariance_;
  return r;
}

void HectorSlam::resetOnTimeJump(const ScanInput& scan, SlamUpdateResult& r)
{
  if (have_scan_ && scan.stamp < last_stamp_ - params_.time_jump_reset_s)
  {
    std::ostringstream ss;
    ss << "time jumped back by " << (last_stamp_ - scan.stamp) << " s (looping bag?): map and pose reset";
    addMessage(r, ss.str());
    reset(reset_pose_);
    r.status = UpdateStatus::RESET_TIME_JUMP;
  }
}

HectorSlam::Prediction HectorSlam::predict(const ScanInput& scan)
{
  Prediction p;
  p.pose = pose_;
  if (have_scan_ && params_.use_odometry_prior && scan.has_odom && have_odom_)
  {
    const Pose2D odom_step = between(last_odom_, scan.odom_pose);
    p.pose = compose(pose_, odom_step);
    p.still = translationNorm(odom_step) < params_.prior_still_trans_m;
    p.odom_turn = std::abs(odom_step.theta);
  }
  if (scan.has_odom)
  {
    last_odom_ = scan.odom_pose;
    have_odom_ = true;
  }
  last_stamp_ = scan.stamp;
  return p;
}

bool HectorSlam::correct(const ScanInput& scan, const Prediction& prediction, SlamUpdateResult& r)
{
  if (!have_scan_)
  {
    if (r.status != UpdateStatus::RESET_TIME_JUMP)
    {
      r.status = UpdateStatus::FIRST_SCAN;
    }
    pose_ = prediction.pose;
    return true;
  }
  if (static_cast<int>(scan.points_base.size()) < params_.match_min_points)
  {
    r.status = UpdateStatus::TOO_FEW_POINTS;
    addMessage(r, "only " + std::to_string(scan.points_base.size()) + " usable scan points: pose from odometry");
    pose_ = prediction.pose;
    return false;
  }
  // Coarse-to-fine match, then accept it or fall back to the prediction.
  RotationSearch search;
  search.range_rad = params_.match_rotation_search;
  search.step_rad = params_.match_rotation_search_step;
  search.score_margin = params_.match_rotation_search_margin;
  r.match = map().match(prediction.still ? still_matcher_ : matcher_, scan.points_base, prediction.pose,
                        params_.match_iterations, prediction.pose, search, params_.match_seed_check_margin);
  const Pose2D corr = between(prediction.pose, r.match.pose);
  const bool too_far = translationNorm(corr) > params_.match_max_correction_m ||
                       std::abs(corr.theta) > params_.match_max_correction_rad +
                                                  params_.match_max_correction_rad_per_rad * prediction.odom_turn;
  if (r.match.degenerate || too_far || r.match.score < params_.match_min_score)
  {
    r.status = UpdateStatus::REJECTED_MATCH;
    std::ostringstream ss;
    ss << "match rejected ("
       << (r.match.degenerate ? "degenerate"
           : too_far          ? "correction too large"
                              : "low score")
       << ", score " << r.match.score << "): pose from odometry";
    addMessage(r, ss.str());
    pose_ = prediction.pose;
    return false;
  }
  r.status = paused_ ? UpdateStatus::PAUSED : UpdateStatus::MATCHED;
  pose_ = r.match.pose;
  covariance_ = r.match.covariance;
  return true;
}

HectorSlam::~HectorSlam()
{
  if (update_thread_.joinable())
  {
    {
      std::lock_guard<std::mutex> lock(update_mutex_);
      stop_ = true;
    }
    update_cv_.notify_all();
    update_thread_.join();
  }
}

void HectorSlam::waitForMapUpdate() const
{
  if (!update_thread_.joinable())
  {
    return;
  }
  std::unique_lock<std::mutex> lock(update_mutex_);
  update_cv_.wait(lock, [this] { return !pending_ || pending_done_; });
}

void HectorSlam::updateThread()
{
  std::unique_lock<std::mutex> lock(update_mutex_);
  for (;;)
  {
    update_cv_.wait(lock, [this] { return stop_ || (pending_ && !pending_done_); });
    if (stop_)
    {
      return;
    }
    lock.unlock();
    const double t0 = threadCpuSeconds();
    // The scan thread touches neither pending_, the maps nor the counts until pending_done_.
    integrate(*pending_, pending_->points_base);
    update_thread_cpu_ms_ += 1e3 * (threadCpuSeconds() - t0);
    lock.lock();
    pending_done_ = true;
    update_cv_.notify_all();
  }
}

void HectorSlam::updateMap(const ScanInput& scan, bool match_accepted, SlamUpdateResult& r)
{
  const Pose2D moved = between(last_map_update_pose_, pose_);
  const bool first = map_updates_ == 0;
  const bool far_enough = translationNorm(moved) > params_.map_update_distance_thresh ||
                          std::abs(moved.theta) > params_.map_update_angle_thresh;
  if (paused_ || !(first || (match_accepted && far_enough)))
  {
    return;
  }
  MapUpdate u;
  const int n = params_.submap_scans;
  if (n > 0 && active_.back()->updates >= n)
  {
    startSubmap(pose_, params_.submap_size, &u);
  }
  u.pose = pose_;
  u.laser = compose(pose_, scan.laser_in_base);
  for (const auto& s : active_)
  {
    // Every active submap takes the scan.
    u.into.push_back(s);
    ++s->updates;
    r.inserted_into.push_back(s->id);
  }
  if (n > 0 && active_.front()->updates >= 2 * n)
  {
    r.finished_submap = active_.front();  // complete once integrated: before the next update() returns
    active_.pop_front();
    u.finishes_front = true;
  }
  r.map_updated = true;
  last_map_update_pose_ = pose_;
  ++map_updates_;
  if (params_.map_update_thread)
  {
    u.points_base = scan.points_base;  // the scan is the caller's once update() returns
    {
      std::lock_guard<std::mutex> lock(update_mutex_);
      pending_ = std::move(u);
      pending_done_ = false;
    }
    update_cv_.notify_all();
    return;
  }
  integrate(u, scan.points_base);
  report(u.extent, r);
}

void HectorSlam::integrate(MapUpdate& u, const std::vector<Eigen::Vector2d>& points_base)
{
  if (u.new_map)
  {
    u.into.back()->map = makeMap(*u.new_map);
  }
  for (const auto& s : u.into)
  {
    const MapExtentEvent e = s->map->integrate(points_base, u.pose, u.laser, params_.map_grow, params_.map_edge_margin);
    if (s == u.into.front())
    {
      u.extent = e;
    }
  }
  map_growths_ += u.extent.grown ? 1 : 0;
  if (u.finishes_front)
  {
    // Only the finest level is read from now on (loop-closure search, composed map). Done here, by the thread that
    // made the grids, so that the memory given back is reused for the next ones (each thread has its malloc arena).
    u.into.front()->map->keepFinestOnly();
  }
}

void HectorSlam::report(const MapExtentEvent& extent, SlamUpdateResult& r)
{
  r.extent = extent;
  std::ostringstream ss;
  if (extent.grown)
  {
    ss << "map grown to " << extent.limits.sizeX() << " x " << extent.limits.sizeY() << " cells, origin ("
       << extent.limits.origin().x() << ", " << extent.limits.origin().y() << ")";
  }
  else if (extent.near_edge)
  {
    ss << "robot near the map edge (map_grow false): " << extent.points_outside << " end points outside the map";
  }
  if (!ss.str().empty())
  {
    addMessage(r, ss.str());
  }
}
}  // namespace slam
}  // namespace alandr
