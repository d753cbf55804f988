// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/slam/graph_slam.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "alandr/common/thread_cpu.h"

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

void GraphSlam::clearGraph()
{
  graph_ = PoseGraph();
  submaps_.clear();
  node_local_.clear();
  closure_edges_.clear();
  pending_closures_.clear();
  last_scan_node_ = -1;
  optimised_ = false;
  nodes_since_search_ = 0;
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
      if (submaps_.empty())
      {
        graph_.setFixed(e.node);  // map = world: the first submap stays where the start pose put it
      }
      submaps_.push_back(std::move(e));
      ++stats_.submaps;
    }
    n = graph_.addNode(predictFromNode(last_scan_node_, r.pose));
    node_local_.push_back(r.pose);
    ++stats_.nodes;
    for (int id : r.inserted_into)
    {
      SubmapEntry& e = submaps_[static_cast<size_t>(id)];
      if (e.scan_nodes.empty())
      {
        // A submap is rigid and moves with the scan that started it.
        PoseGraphEdge edge;
        edge.from = n;
        edge.to = e.node;
        edge.relative = between(r.pose, e.submap->origin);
        edge.information = local_info;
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
    Job job;
    job.kind = Job::MATCHER;
    job.id = r.finished_submap->id;
    submit(std::move(job));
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
    std::shared_ptr<const Submap> submap;
    const CorrelativeMatcher* matcher;
    Pose2D seed;  ///< the node's pose in the submap's SLAM-frame coordinates, as the graph has it now
  };
  std::vector<Candidate> candidates;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const Pose2D at = graph_.pose(job.id);
    for (int id = 0; id <= job.newest_searchable && id < static_cast<int>(submaps_.size()); ++id)
    {
      const SubmapEntry& e = submaps_[static_cast<size_t>(id)];
      if (e.matcher && passedNear(e, at))
      {
        candidates.push_back(
            {e.node, e.submap, e.matcher.get(), compose(e.submap->origin, between(graph_.pose(e.node), at))});
      }
    }
  }
  const Eigen::Vector3d floor(params_.loop_sigma_m * params_.loop_sigma_m, params_.loop_sigma_m * params_.loop_sigma_m,
                              params_.loop_sigma_rad * params_.loop_sigma_rad);
  std::vector<PoseGraphEdge> closures;
  for (const Candidate& c : candidates)
  {
    const CorrelativeMatch m = c.matcher->match(job.points, c.seed);
    if (!m.found)
    {
      continue;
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
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.loop_searches += static_cast<int>(candidates.size());
  for (const PoseGraphEdge& edge : closures)
  {
    graph_.addEdge(edge);
    closure_edges_.push_back(graph_.edges() - 1);
    pending_closures_.push_back(graph_.edges() - 1);
    ++stats_.loop_closures;
  }
}

bool GraphSlam::passedNear(const SubmapEntry& e, const Pose2D& at) const
{
  const double d2 = params_.loop_search_distance_m * params_.loop_search_distance_m;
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
  {
    std::lock_guard<std::mutex> lock(mutex_);
    copy = graph_;
    optimised_closures = pending_closures_.size();
    anchor = last_scan_node_;
  }
  copy.optimize(graph_options_);
  std::lock_guard<std::mutex> lock(mutex_);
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
  stats_.rejected_closures =
      static_cast<int>(std::count_if(closure_edges_.begin(), closure_edges_.end(),
                                     [this](size_t i) { return graph_.edgeChi2(i) > params_.loop_max_chi2; }));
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
  return stats_;
}

Pose2D GraphSlam::mapPose(const ScanPose& s) const
{
  return s.node < 0 || !optimised_ ? s.pose : compose(graph_.pose(s.node), s.from_node);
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

void GraphSlam::composeMap(grid::MapLimits& limits, std::vector<float>& logodds) const
{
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
    const grid::MapLimits& l = e.submap->map->finest().limits();
    Eigen::AlignedBox2d box;
    for (int corner = 0; corner < 4; ++corner)
    {
      const Eigen::Vector2d c(corner & 1 ? l.sizeX() : 0, corner & 2 ? l.sizeY() : 0);
      box.extend(transformPoint(to_map.back(), l.mapToWorld(c)));
    }
    boxes.push_back(box);
    all.extend(box);
  }
  // On the submaps' own cell lattice (their origins are all snapped alike, see HectorSlam), so that a submap at its
  // start pose is copied cell for cell.
  const Eigen::Vector2d o0 = submaps_.front().submap->map->finest().limits().origin();
  const Eigen::Vector2d origin =
      o0 + ((all.min() - o0) / res + Eigen::Vector2d::Constant(1e-9)).array().floor().matrix() * res;
  const int sx = static_cast<int>(std::ceil((all.max().x() - origin.x()) / res - 1e-9));
  const int sy = static_cast<int>(std::ceil((all.max().y() - origin.y()) / res - 1e-9));
  limits = grid::MapLimits(res, origin, sx, sy);
  logodds.assign(static_cast<size_t>(sx) * static_cast<size_t>(sy), 0.0f);
  for (size_t k = 0; k < submaps_.size(); ++k)
  {
    // Every map cell whose centre falls in the submap samples the submap's cell there (no holes when rotated).
    const grid::OccupancyGrid& g = submaps_[k].submap->map->finest();
    const Pose2D back = inverse(to_map[k]);
    const Eigen::Vector2i c0 = limits.cellIndex(boxes[k].min()).cwiseMax(Eigen::Vector2i(0, 0));
    const Eigen::Vector2i c1 = limits.cellIndex(boxes[k].max()).cwiseMin(Eigen::Vector2i(sx - 1, sy - 1));
    for (int y = c0.y(); y <= c1.y(); ++y)
    {
      for (int x = c0.x(); x <= c1.x(); ++x)
      {
        const Eigen::Vector2i cell = g.limits().cellIndex(transformPoint(back, limits.cellCenter({x, y})));
        if (g.limits().contains(cell))
        {
          logodds[static_cast<size_t>(y) * static_cast<size_t>(sx) + static_cast<size_t>(x)] +=
              g.logOdds(cell.x(), cell.y());
        }
      }
    }
  }
}
}  // namespace slam
}  // namespace alandr
