// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/slam/graph_slam.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "alandr/common/thread_cpu.h"
#include "alandr/slam/scan_filter.h"

namespace alandr
{
namespace slam
{
namespace
{
/// False for a scan that leaves a direction of translation free, such as two parallel walls of a corridor: it
/// matches anywhere along it.
bool constrainsTranslation(const Eigen::Matrix3d& hessian, double min_ratio)
{
  const Eigen::Vector2d ev =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(hessian.topLeftCorner<2, 2>()).eigenvalues();
  return ev[1] > 0.0 && ev[0] >= min_ratio * ev[1];
}

Eigen::Matrix3d information(double sigma_m, double sigma_rad)
{
  return Eigen::Vector3d(1.0 / (sigma_m * sigma_m), 1.0 / (sigma_m * sigma_m), 1.0 / (sigma_rad * sigma_rad))
      .asDiagonal();
}
}  // namespace

GraphSlam::GraphSlam(const SlamParams& params, bool background)
    : params_(params), front_end_(params), pose_(params.initial_pose), background_(background)
{
  graph_options_.loss = "huber";
  graph_options_.loss_scale = params_.loop_huber_scale;
  if (background_)
  {
    worker_ = std::thread(&GraphSlam::work, this);
  }
}

GraphSlam::~GraphSlam()
{
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (worker_.joinable())
  {
    worker_.join();
  }
}

Pose2D GraphSlam::predictFromNode(int node, const Pose2D& local) const
{
  if (node < 0)
  {
    return local;  // nothing optimised yet: the SLAM frame is the map frame
  }
  return compose(graph_.pose(node), between(node_local_[static_cast<size_t>(node)], local));
}

GraphSlamUpdate GraphSlam::update(const ScanInput& scan)
{
  GraphSlamUpdate u;
  u.front_end = front_end_.update(scan);
  const SlamUpdateResult& r = u.front_end;
  if (r.status == UpdateStatus::RESET_TIME_JUMP)
  {
    // The front end starts a new map: the scans so far keep their poses, the graph starts again.
    waitIdle();
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& p : scans_)
    {
      p = ScanPose{-1, Pose2D(), mapPose(p)};
    }
    clearGraph();
  }
  submitMatchers();
  if (r.map_updated)
  {
    addNode(scan, r);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  ScanPose p;
  p.node = last_scan_node_;
  if (p.node >= 0)
  {
    p.from_node = between(node_local_[static_cast<size_t>(p.node)], r.pose);
  }
  p.pose = r.pose;
  scans_.push_back(p);
  u.pose = mapPose(p);
  pose_ = u.pose;
  u.new_closures = stats_.loop_closures - closures_reported_;
  closures_reported_ = stats_.loop_closures;
  return u;
}

void GraphSlam::submitMatchers()
{
  // A submap finished by the last update is complete once the front end has integrated that update: always so
  // after the front end's next update() (map_update_thread), and no search reaches it before (newest_searchable).
  for (int id : finished_)
  {
    Job job;
    job.kind = Job::MATCHER;
    job.id = id;
    submit(std::move(job));
  }
  finished_.clear();
}

void GraphSlam::clearGraph()
{
  graph_ = PoseGraph();
  submaps_.clear();
  node_local_.clear();
  node_travel_.clear();
  last_closure_node_ = -1;
  closure_edges_.clear();
  pending_closures_.clear();
  const int placements = composed_.placements;
  composed_ = ComposedMap();
  composed_.placements = placements;
  last_scan_node_ = -1;
  optimised_ = false;
  nodes_since_search_ = 0;
  finished_.clear();
  nodes_since_optimise_ = 0;
  closures_reported_ = stats_.loop_closures;
}

void GraphSlam::reset(const Pose2D& pose)
{
  waitIdle();
  front_end_.reset(pose);
  std::lock_guard<std::mutex> lock(mutex_);
  clearGraph();
  scans_.clear();
  pose_ = pose;
}

void GraphSlam::addNode(const ScanInput& scan, const SlamUpdateResult& r)
{
  const Eigen::Matrix3d local_info = information(params_.local_sigma_m, params_.local_sigma_rad);
  bool pending = false;
  int n = -1;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    // Submaps this scan started get their node first, placed as the last scan node predicts.
    for (const auto& active : front_end_.activeSubmaps())
    {
      if (active->id < static_cast<int>(submaps_.size()))
      {
        continue;
      }
      SubmapEntry e;
      e.submap = active;
      e.node = graph_.addNode(predictFromNode(last_scan_node_, active->origin));
      node_local_.push_back(active->origin);
      node_travel_.push_back(last_scan_node_ < 0 ? 0.0 : node_travel_[static_cast<size_t>(last_scan_node_)]);
      if (submaps_.empty())
      {
        graph_.setFixed(e.node);  // map = world: the first submap stays where the start pose put it
      }
      submaps_.push_back(std::move(e));
      ++stats_.submaps;
    }
    n = graph_.addNode(predictFromNode(last_scan_node_, r.pose));
    node_local_.push_back(r.pose);
    double travel = 0.0;
    if (last_scan_node_ >= 0)
    {
      const size_t last = static_cast<size_t>(last_scan_node_);
      travel = node_travel_[last] + translationNorm(between(node_local_[last], r.pose));
    }
    node_travel_.push_back(travel);
    ++stats_.nodes;
    for (int id : r.inserted_into)
    {
      // A submap is rigid and moves with one of its scans: the one that started it (its frame's), and from its middle
      // scan on that one instead. What a submap holds is drawn by all of its scans, each where the front end put it,
      // so it drifts from its first scan's frame as they come; its middle scan sits in it best (docs/slam.md). The
      // first submap keeps its first scan, the start pose.
      SubmapEntry& e = submaps_[static_cast<size_t>(id)];
      const bool middle = id > 0 && e.scan_nodes.size() == static_cast<size_t>(params_.submap_scans);
      if (e.scan_nodes.empty() || middle)
      {
        PoseGraphEdge edge;
        edge.from = n;
        edge.to = e.node;
        edge.relative = between(r.pose, e.submap->origin);
        edge.information = local_info;
        if (middle)
        {
          graph_.setEdgeEnabled(e.anchor_edge, false);
          graph_.setPose(e.node, compose(graph_.pose(n), edge.relative));
        }
        e.anchor_edge = graph_.edges();
        graph_.addEdge(edge);
      }
      e.scan_nodes.push_back(n);
    }
    if (last_scan_node_ >= 0)
    {
      // The front end's motion between two nodes, as uncertain as local_sigma_* say.
      PoseGraphEdge edge;
      edge.from = last_scan_node_;
      edge.to = n;
      edge.relative = between(node_local_[static_cast<size_t>(last_scan_node_)], r.pose);
      edge.information = local_info;
      graph_.addEdge(edge);
    }
    last_scan_node_ = n;
  }
  if (r.finished_submap && params_.loop_closure)
  {
    finished_.push_back(r.finished_submap->id);  // its matcher from the next update on: see submitMatchers
  }
  // A finished submap that shares scans with an active one (the newest finished) overlaps the robot's view anyway:
  // matching it closes no loop. Until there is an older one (always, with one map) no search is queued.
  const int newest_searchable = front_end_.activeSubmaps().front()->id - 2;
  if (params_.loop_closure && ++nodes_since_search_ >= params_.loop_search_every)
  {
    nodes_since_search_ = 0;
    if (newest_searchable >= 0)
    {
      Job job;
      job.kind = Job::SEARCH;
      job.id = n;
      job.newest_searchable = newest_searchable;
      job.points = scan.points_base;
      submit(std::move(job));
    }
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pending = !pending_closures_.empty();
  }
  if (params_.optimize_every > 0 && ++nodes_since_optimise_ >= params_.optimize_every && pending)
  {
    nodes_since_optimise_ = 0;
    submit(Job());
  }
}

void GraphSlam::submit(Job job)
{
  if (!background_)
  {
    run(job);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  cv_.notify_all();
}

void GraphSlam::run(const Job& job)
{
  const double t0 = threadCpuSeconds();
  switch (job.kind)
  {
    case Job::MATCHER:
      buildMatcher(job.id);
      break;
    case Job::SEARCH:
      searchLoops(job);
      break;
    case Job::OPTIMISE:
      optimise();
      break;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.backend_cpu_ms_total += 1e3 * (threadCpuSeconds() - t0);
}

void GraphSlam::buildMatcher(int submap)
{
  std::shared_ptr<const Submap> s;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    s = submaps_[static_cast<size_t>(submap)].submap;
  }
  CorrelativeMatcherParams cp;
  cp.linear_window_m = params_.loop_linear_window_m;
  cp.angular_window_rad = params_.loop_angular_window_rad;
  cp.min_score = params_.loop_min_score;
  auto matcher = std::make_unique<CorrelativeMatcher>(s->map->finest(), cp);  // a finished submap no longer changes
  std::lock_guard<std::mutex> lock(mutex_);
  submaps_[static_cast<size_t>(submap)].matcher = std::move(matcher);
}

void GraphSlam::searchLoops(const Job& job)
{
  if (job.points.size() < static_cast<size_t>(params_.match_min_points))
  {
    return;
  }
  struct Candidate
  {
    int node;
    int id;  ///< the submap's
    std::shared_ptr<const Submap> submap;
    const CorrelativeMatcher* matcher;
    Pose2D seed;          ///< the node's pose in the submap's SLAM-frame coordinates, as the graph has it now
    bool closed = false;  ///< the search gave a closure
  };
  std::vector<Candidate> candidates;
  double linear_window = params_.loop_linear_window_m, angular_window = params_.loop_angular_window_rad;
  Pose2D at;  // the node's pose in the graph
  {
    std::lock_guard<std::mutex> lock(mutex_);
    // Drift grows with the travel since the last closure, and so do the windows (loop_window_growth_per_m).
    const double travel =
        node_travel_[static_cast<size_t>(job.id)] -
        (last_closure_node_ < 0 ? 0.0 : node_travel_[static_cast<size_t>(std::min(last_closure_node_, job.id))]);
    linear_window = std::min(linear_window + params_.loop_window_growth_per_m * travel,
                             linear_window * params_.loop_window_max_scale);
    if (params_.loop_linear_window_m > 0.0)
    {
      angular_window = std::min(M_PI, angular_window * linear_window / params_.loop_linear_window_m);
    }
    stats_.loop_window_max_m = std::max(stats_.loop_window_max_m, linear_window);
    const double distance = params_.loop_search_distance_m + linear_window - params_.loop_linear_window_m;
    at = graph_.pose(job.id);
    for (int id = 0; id <= job.newest_searchable && id < static_cast<int>(submaps_.size()); ++id)
    {
      const SubmapEntry& e = submaps_[static_cast<size_t>(id)];
      if (!e.matcher || !passedNear(e, at, distance))
      {
        continue;
      }
      // Searched in vain from nearly here (loop_retry_distance_m): the scan sees what it saw then.
      if (e.missed_at)
      {
        const Pose2D moved = between(*e.missed_at, at);
        if (translationNorm(moved) < params_.loop_retry_distance_m &&
            std::abs(moved.theta) < params_.loop_retry_angle_rad)
        {
          ++stats_.loop_searches_skipped;
          continue;
        }
      }
      candidates.push_back(
          {e.node, id, e.submap, e.matcher.get(), compose(e.submap->origin, between(graph_.pose(e.node), at))});
    }
  }
  const Eigen::Vector3d floor(params_.loop_sigma_m * params_.loop_sigma_m, params_.loop_sigma_m * params_.loop_sigma_m,
                              params_.loop_sigma_rad * params_.loop_sigma_rad);
  std::vector<PoseGraphEdge> closures;
  long scored = 0;
  // Neighbouring beams on a near wall hit the same few cells: the search scores a thinned scan, which costs a
  // fraction of the full one and weighs far walls as much as near ones. The refinement below uses every point.
  std::vector<Eigen::Vector2d> sparse;
  thinPoints(job.points, params_.loop_point_spacing_m, sparse);
  for (Candidate& c : candidates)
  {
    const CorrelativeMatch m = c.matcher->match(sparse, c.seed, linear_window, angular_window);
    scored += m.candidates_scored;
    if (!m.found || m.at_window_edge)
    {
      continue;  // on the window's border the best pose may be a slope rising out of it, not a peak
    }
    // The lattice pose refined on the finest level; the refined match's covariance (large along a corridor, where
    // the scan cannot say how far along it is) plus the closure's own uncertainty becomes the edge's: an ambiguous
    // closure then only constrains what the scan sees.
    const MatchResult fine = refine_matcher_.match(c.submap->map->finest(), job.points, m.pose, 10);
    if (fine.degenerate || translationNorm(between(m.pose, fine.pose)) > 2.0 * params_.map_resolution ||
        !constrainsTranslation(fine.hessian, params_.loop_min_eigen_ratio))
    {
      continue;
    }
    PoseGraphEdge edge;
    edge.from = c.node;
    edge.to = job.id;
    edge.relative = between(c.submap->origin, fine.pose);  // the submap frame is axis-aligned: same axes as the match
    edge.information = (fine.covariance + Eigen::Matrix3d(floor.asDiagonal())).inverse();
    edge.robust = true;
    closures.push_back(edge);
    c.closed = true;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.loop_searches += static_cast<int>(candidates.size());
  stats_.loop_candidates_scored += scored;
  for (const Candidate& c : candidates)
  {
    SubmapEntry& e = submaps_[static_cast<size_t>(c.id)];
    e.missed_at = c.closed ? std::nullopt : std::optional<Pose2D>(at);
  }
  for (const PoseGraphEdge& edge : closures)
  {
    addClosureEdge(edge);
  }
}

void GraphSlam::addClosureEdge(const PoseGraphEdge& edge)
{
  graph_.addEdge(edge);
  last_closure_node_ = std::max(last_closure_node_, edge.to);
  closure_edges_.push_back(graph_.edges() - 1);
  pending_closures_.push_back(graph_.edges() - 1);
  ++stats_.loop_closures;
}

bool GraphSlam::addLoopClosure(int submap, const Pose2D& pose)
{
  const int first_active = front_end_.activeSubmaps().front()->id;  // submaps before it are finished
  std::lock_guard<std::mutex> lock(mutex_);
  if (last_scan_node_ < 0 || submap < 0 || submap >= first_active || submap >= static_cast<int>(submaps_.size()))
  {
    return false;
  }
  const SubmapEntry& e = submaps_[static_cast<size_t>(submap)];
  PoseGraphEdge edge;
  edge.from = e.node;
  edge.to = last_scan_node_;
  edge.relative = between(e.submap->origin, pose);
  edge.information = information(params_.loop_sigma_m, params_.loop_sigma_rad);
  edge.robust = true;
  addClosureEdge(edge);
  return true;
}

bool GraphSlam::passedNear(const SubmapEntry& e, const Pose2D& at, double distance) const
{
  const double d2 = distance * distance;
  return std::any_of(e.scan_nodes.begin(), e.scan_nodes.end(),
                     [&](int n)
                     {
                       const Pose2D& p = graph_.pose(n);
                       return (p.x - at.x) * (p.x - at.x) + (p.y - at.y) * (p.y - at.y) <= d2;
                     });
}

void GraphSlam::optimise()
{
  // On a copy, so that scans keep coming in meanwhile; nodes added since are then moved with the newest scan node
  // the copy had.
  PoseGraph copy;
  size_t optimised_closures = 0;
  int anchor = -1;
  std::vector<size_t> closures;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    copy = graph_;
    optimised_closures = pending_closures_.size();
    anchor = last_scan_node_;
    closures = closure_edges_;
  }
  copy.optimize(graph_options_);
  // A closure the others out-vote ends far from what it measured (the robust loss only bounds its pull): it is
  // switched off, and the graph is optimised again without it (once per optimisation; it stays off).
  std::vector<size_t> dropped;
  for (size_t i : closures)
  {
    if (copy.edgeEnabled(i) && copy.edgeChi2(i) > params_.loop_max_chi2)
    {
      copy.setEdgeEnabled(i, false);
      dropped.push_back(i);
    }
  }
  if (!dropped.empty())
  {
    copy.optimize(graph_options_);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  for (size_t i : dropped)
  {
    graph_.setEdgeEnabled(i, false);
  }
  const Pose2D correction = compose(copy.pose(anchor), inverse(graph_.pose(anchor)));
  for (size_t i = 0; i < graph_.nodes(); ++i)
  {
    const int node = static_cast<int>(i);
    graph_.setPose(node, i < copy.nodes() ? copy.pose(node) : compose(correction, graph_.pose(node)));
  }
  pending_closures_.erase(pending_closures_.begin(),
                          pending_closures_.begin() + static_cast<std::ptrdiff_t>(optimised_closures));
  ++stats_.optimisations;
  optimised_ = true;
  auto rejected = [this](size_t i) { return !graph_.edgeEnabled(i) || graph_.edgeChi2(i) > params_.loop_max_chi2; };
  stats_.rejected_closures = static_cast<int>(std::count_if(closure_edges_.begin(), closure_edges_.end(), rejected));
}

void GraphSlam::waitIdle()
{
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock, [this] { return jobs_.empty() && !busy_; });
}

void GraphSlam::work()
{
  for (;;)
  {
    Job job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return stop_ || !jobs_.empty(); });
      if (stop_)
      {
        return;  // what is queued is dropped: the graph goes with this object
      }
      job = std::move(jobs_.front());
      jobs_.pop_front();
      busy_ = true;
    }
    run(job);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      busy_ = false;
    }
    cv_.notify_all();
  }
}

void GraphSlam::finish()
{
  front_end_.waitForMapUpdate();
  submitMatchers();
  waitIdle();
  bool pending = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pending = !pending_closures_.empty();
  }
  if (pending)
  {
    optimise();
  }
}

GraphSlamStats GraphSlam::stats() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  GraphSlamStats s = stats_;
  s.map_placements = composed_.placements;
  return s;
}

Pose2D GraphSlam::mapPose(const ScanPose& s) const
{
  return s.node < 0 || !optimised_ ? s.pose : compose(graph_.pose(s.node), s.from_node);
}

Pose2D GraphSlam::submapPose(int id) const
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (id < 0 || id >= static_cast<int>(submaps_.size()))
  {
    throw std::out_of_range("GraphSlam::submapPose: no submap " + std::to_string(id) + " (the graph has " +
                            std::to_string(submaps_.size()) + ")");
  }
  return graph_.pose(submaps_[static_cast<size_t>(id)].node);
}

std::vector<Pose2D> GraphSlam::trajectory() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<Pose2D> poses;
  poses.reserve(scans_.size());
  for (const auto& s : scans_)
  {
    poses.push_back(mapPose(s));
  }
  return poses;
}

namespace
{
/// The whole of grid limits 'l', as a box in its own (SLAM-frame) coordinates.
Eigen::AlignedBox2d gridBox(const grid::MapLimits& l)
{
  return Eigen::AlignedBox2d(l.origin(), l.mapToWorld(Eigen::Vector2d(l.sizeX(), l.sizeY())));
}

/// The cells of g that some scan reached, as a box in g's coordinates; empty when there are none.
Eigen::AlignedBox2d knownBox(const grid::OccupancyGrid& g)
{
  const Eigen::AlignedBox2i cells = g.knownCells();
  if (cells.isEmpty())
  {
    return Eigen::AlignedBox2d();
  }
  return Eigen::AlignedBox2d(g.limits().mapToWorld(cells.min().cast<double>()),
                             g.limits().mapToWorld((cells.max() + Eigen::Vector2i(1, 1)).cast<double>()));
}

/// The box (map frame) that 'region' (SLAM frame) covers when placed by to_map.
Eigen::AlignedBox2d placedBox(const Eigen::AlignedBox2d& region, const Pose2D& to_map)
{
  Eigen::AlignedBox2d box;
  for (int corner = 0; corner < 4; ++corner)
  {
    box.extend(transformPoint(to_map, region.corner(static_cast<Eigen::AlignedBox2d::CornerType>(corner))));
  }
  return box;
}

/// How far a point of 'region' moves at most between placements a and b: at a corner, as the motion is affine.
double placementMove(const Eigen::AlignedBox2d& region, const Pose2D& a, const Pose2D& b)
{
  double most = 0.0;
  for (int corner = 0; corner < 4; ++corner)
  {
    const Eigen::Vector2d c = region.corner(static_cast<Eigen::AlignedBox2d::CornerType>(corner));
    most = std::max(most, (transformPoint(a, c) - transformPoint(b, c)).norm());
  }
  return most;
}

/// Limits covering 'box' on the cell lattice through 'lattice' (a cell corner).
grid::MapLimits latticeLimits(const Eigen::Vector2d& lattice, double res, const Eigen::AlignedBox2d& box)
{
  const Eigen::Vector2d origin =
      lattice + ((box.min() - lattice) / res + Eigen::Vector2d::Constant(1e-9)).array().floor().matrix() * res;
  const int sx = static_cast<int>(std::ceil((box.max().x() - origin.x()) / res - 1e-9));
  const int sy = static_cast<int>(std::ceil((box.max().y() - origin.y()) / res - 1e-9));
  return grid::MapLimits(res, origin, std::max(sx, 1), std::max(sy, 1));
}

/// Calls f(index in 'limits', log-odds) for every cell of 'limits' within 'box' whose centre falls in grid g placed
/// by to_map: each map cell samples the submap's cell there (no holes when rotated). The centres' positions in g's
/// cells are stepped along each row (the placement is affine), not transformed one by one.
template <class F>
void sampleSubmap(const grid::OccupancyGrid& g, const Pose2D& to_map, const Eigen::AlignedBox2d& box,
                  const grid::MapLimits& limits, F&& f)
{
  const Pose2D back = inverse(to_map);
  const grid::MapLimits& gl = g.limits();
  const Eigen::Vector2i c0 = limits.cellIndex(box.min()).cwiseMax(Eigen::Vector2i(0, 0));
  const Eigen::Vector2i c1 =
      limits.cellIndex(box.max()).cwiseMin(Eigen::Vector2i(limits.sizeX() - 1, limits.sizeY() - 1));
  const double c = std::cos(back.theta), s = std::sin(back.theta);
  const double k = limits.resolution() / gl.resolution();
  const Eigen::Vector2d step_x(c * k, s * k), step_y(-s * k, c * k);
  const Eigen::Vector2d first = gl.worldToMap(transformPoint(back, limits.cellCenter({c0.x(), c0.y()})));
  const int gx = gl.sizeX(), gy = gl.sizeY();
  for (int y = c0.y(); y <= c1.y(); ++y)
  {
    Eigen::Vector2d m = first + static_cast<double>(y - c0.y()) * step_y;
    size_t out = static_cast<size_t>(y) * static_cast<size_t>(limits.sizeX()) + static_cast<size_t>(c0.x());
    for (int x = c0.x(); x <= c1.x(); ++x, m += step_x, ++out)
    {
      const int cx = static_cast<int>(std::floor(m.x())), cy = static_cast<int>(std::floor(m.y()));
      if (cx >= 0 && cy >= 0 && cx < gx && cy < gy)
      {
        f(out, g.logOdds(cx, cy));
      }
    }
  }
}

/// Offset in cells of b's origin from a's (both on one lattice).
Eigen::Vector2i latticeOffset(const grid::MapLimits& a, const grid::MapLimits& b)
{
  const Eigen::Vector2d d = (b.origin() - a.origin()) / a.resolution();
  return Eigen::Vector2i(static_cast<int>(std::lround(d.x())), static_cast<int>(std::lround(d.y())));
}
}  // namespace

void GraphSlam::updateComposed(int first_active, const std::vector<Pose2D>& to_map,
                               const Eigen::AlignedBox2d& box) const
{
  ComposedMap& c = composed_;
  const double res = params_.map_resolution;
  const grid::MapLimits& first = submaps_.front().submap->map->finest().limits();
  if (c.sum.empty() || !gridBox(c.limits).contains(box))
  {
    // Grown by a tenth of its size on each side (and 2 m), so that growing is rare; the sums move over unchanged.
    Eigen::AlignedBox2d want = box;
    if (!c.sum.empty())
    {
      want.extend(gridBox(c.limits));
    }
    const Eigen::Vector2d margin = (0.1 * want.sizes()).array() + 2.0;
    want = Eigen::AlignedBox2d(want.min() - margin, want.max() + margin);
    const grid::MapLimits grown = latticeLimits(first.origin(), res, want);
    std::vector<double> sum(static_cast<size_t>(grown.sizeX()) * static_cast<size_t>(grown.sizeY()), 0.0);
    std::vector<uint16_t> known(sum.size(), 0);
    if (!c.sum.empty())
    {
      const Eigen::Vector2i o = latticeOffset(grown, c.limits);
      for (int y = 0; y < c.limits.sizeY(); ++y)
      {
        const size_t from = static_cast<size_t>(y) * static_cast<size_t>(c.limits.sizeX());
        const size_t to =
            static_cast<size_t>(y + o.y()) * static_cast<size_t>(grown.sizeX()) + static_cast<size_t>(o.x());
        std::copy_n(c.sum.begin() + from, c.limits.sizeX(), sum.begin() + to);
        std::copy_n(c.known.begin() + from, c.limits.sizeX(), known.begin() + to);
      }
    }
    c.limits = grown;
    c.sum = std::move(sum);
    c.known = std::move(known);
  }
  const int finished = std::min<int>(first_active, static_cast<int>(submaps_.size()));
  c.placed.resize(submaps_.size(), 0);
  c.placed_at.resize(submaps_.size());
  c.known_region.resize(submaps_.size());
  const double tolerance = params_.map_compose_tolerance_cells * res;
  std::vector<int> moved;
  size_t again = 0;  // of those, already summed in somewhere else (each costs two passes)
  for (int k = 0; k < finished; ++k)
  {
    const size_t i = static_cast<size_t>(k);
    if (!c.placed[i])
    {
      c.known_region[i] = knownBox(submaps_[i].submap->map->finest());  // it is finished: once
      moved.push_back(k);
    }
    else if (placementMove(c.known_region[i], c.placed_at[i], to_map[i]) > tolerance)
    {
      moved.push_back(k);
      ++again;
    }
  }
  auto add = [&c](size_t j, float v)
  {
    c.sum[j] += v;
    if (v != 0.0f)
    {
      ++c.known[j];
    }
  };
  auto subtract = [&c](size_t j, float v)
  {
    c.sum[j] -= v;
    if (v != 0.0f)
    {
      --c.known[j];
    }
  };
  auto sample = [&](int k, const Pose2D& at, auto&& f)
  {
    const size_t i = static_cast<size_t>(k);
    if (!c.known_region[i].isEmpty())
    {
      sampleSubmap(submaps_[i].submap->map->finest(), at, placedBox(c.known_region[i], at), c.limits, f);
    }
  };
  if (moved.size() + again > static_cast<size_t>(finished))
  {
    // Most moved (a closure): summing every finished submap afresh costs less than taking each out and back in.
    std::fill(c.sum.begin(), c.sum.end(), 0.0);
    std::fill(c.known.begin(), c.known.end(), 0);
    moved.resize(static_cast<size_t>(finished));
    std::iota(moved.begin(), moved.end(), 0);
    std::fill(c.placed.begin(), c.placed.end(), 0);
  }
  for (int k : moved)
  {
    const size_t i = static_cast<size_t>(k);
    if (c.placed[i])
    {
      sample(k, c.placed_at[i], subtract);
    }
    sample(k, to_map[i], add);
    c.placed[i] = 1;
    c.placed_at[i] = to_map[i];
    ++c.placements;
  }
}

void GraphSlam::composeMap(grid::MapLimits& limits, std::vector<float>& logodds) const
{
  front_end_.waitForMapUpdate();  // the active submaps' grids are then complete
  std::lock_guard<std::mutex> lock(mutex_);
  const double res = params_.map_resolution;
  if (submaps_.empty())
  {
    limits = grid::MapLimits(res, Eigen::Vector2d::Zero(), 1, 1);
    logodds.assign(1, 0.0f);
    return;
  }
  // Each submap's SLAM-frame coordinates -> map (its optimised pose after its origin), and its bounding box there.
  std::vector<Pose2D> to_map;
  std::vector<Eigen::AlignedBox2d> boxes;
  Eigen::AlignedBox2d all;
  for (const auto& e : submaps_)
  {
    to_map.push_back(compose(graph_.pose(e.node), inverse(e.submap->origin)));
    boxes.push_back(placedBox(gridBox(e.submap->map->finest().limits()), to_map.back()));
    all.extend(boxes.back());
  }
  // On the submaps' own cell lattice (their origins are all snapped alike, see HectorSlam), so that a submap at its
  // start pose is copied cell for cell.
  limits = latticeLimits(submaps_.front().submap->map->finest().limits().origin(), res, all);
  const int first_active = front_end_.activeSubmaps().front()->id;
  updateComposed(first_active, to_map, all);
  const ComposedMap& c = composed_;
  const int sx = limits.sizeX(), sy = limits.sizeY();
  logodds.assign(static_cast<size_t>(sx) * static_cast<size_t>(sy), 0.0f);
  const Eigen::Vector2i o = latticeOffset(c.limits, limits);
  for (int y = 0; y < sy; ++y)
  {
    const size_t from =
        static_cast<size_t>(y + o.y()) * static_cast<size_t>(c.limits.sizeX()) + static_cast<size_t>(o.x());
    float* row = logodds.data() + static_cast<size_t>(y) * static_cast<size_t>(sx);
    for (int x = 0; x < sx; ++x)
    {
      if (c.known[from + static_cast<size_t>(x)] != 0)
      {
        row[x] = static_cast<float>(c.sum[from + static_cast<size_t>(x)]);
      }
    }
  }
  for (size_t k = static_cast<size_t>(std::max(first_active, 0)); k < submaps_.size(); ++k)
  {
    sampleSubmap(submaps_[k].submap->map->finest(), to_map[k], boxes[k], limits,
                 [&logodds](size_t j, float v) { logodds[j] += v; });
  }
}
}  // namespace slam
}  // namespace alandr
