// SPDX-License-Identifier: BSD-3-Clause
// Graph SLAM: the Hector-style front end (HectorSlam with submaps) behind a pose graph that closes loops, as
// cartographer's global SLAM does (Hess et al., "Real-time loop closure in 2D LIDAR SLAM", ICRA 2016, sec. V).
// Steps per scan: (1) the front end matches the scan against its older active submap and gives its pose in the SLAM
// (local) frame; (2) a scan that updated the map becomes a graph node, tied to the previous node by the front end's
// motion, and a new submap becomes a node tied rigidly to the scan that started it, and from its middle scan on (its
// scan submap_scans counting from 0, the first of the next submap) to that one instead, except the first submap; (3)
// every loop_search_every-th node is searched, with the branch-and-bound correlative matcher (correlative_matcher.h)
// refined by Gauss-Newton, in every finished submap that shares no scan with an active one and holds a scan taken
// within loop_search_distance_m of the node's optimised pose, unless its last search closed no loop from within
// loop_retry_distance_m (the scan thinned to loop_point_spacing_m; distance and search windows grow with the travel
// since the last closure, loop_window_growth_per_m); a match scoring at least loop_min_score, inside the search window
// (not on its border) and fixing both directions of translation becomes a loop-closure edge with a robust (Huber) loss;
// (4) every optimize_every nodes with new closures (and at finish()) the graph is optimised with Ceres (pose_graph.h),
// the first submap held where the start pose put it, so that map = world when the start pose is known; a closure whose
// chi2 then exceeds loop_max_chi2 is switched off and the graph optimised again. The pose of a scan in the map is its
// node's (or the last node's) optimised pose composed with the front end's motion since. Results are returned, never
// printed. Threads: one caller. With background = true the loop-closure search and the optimisation (steps 3-4) run in
// a thread of their own, on a copy of the graph, and their result is taken in when it is done (slam_node); with false
// (slam_bench, the tests) they run inside update(), so that a run is repeatable to the bit. The reasons for these
// rules, with figures: docs/slam.md.
#ifndef ALANDR_SLAM_GRAPH_SLAM_H
#define ALANDR_SLAM_GRAPH_SLAM_H

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <Eigen/Geometry>

#include "alandr/slam/correlative_matcher.h"
#include "alandr/slam/hector_slam.h"
#include "alandr/slam/pose_graph.h"

namespace alandr
{
namespace slam
{
/// What the back end did over a run.
struct GraphSlamStats
{
  int nodes = 0;                    ///< scans in the graph
  int submaps = 0;                  ///< submaps started
  int loop_searches = 0;            ///< node x submap searches run
  int loop_searches_skipped = 0;    ///< ... not run: the submap's last search closed nothing, from nearly here
  long loop_candidates_scored = 0;  ///< by those searches (CorrelativeMatch::candidates_scored): their work, untimed
  int loop_closures = 0;            ///< closures accepted into the graph
  int rejected_closures = 0;        ///< closures switched off, or above loop_max_chi2 after the last optimisation
  int optimisations = 0;
  double loop_window_max_m = 0.0;     ///< widest linear search window used (loop_window_growth_per_m)
  int map_placements = 0;             ///< finished submaps summed into the composed map, or moved in it (composeMap)
  double backend_cpu_ms_total = 0.0;  ///< matcher set-up, search and optimisation: CPU time of the thread doing them
};

struct GraphSlamUpdate
{
  SlamUpdateResult front_end;  ///< the front end's result; its pose is in the SLAM (local) frame
  Pose2D pose;                 ///< base_link in the map frame: the front end's pose corrected by the graph
  int new_closures = 0;        ///< loop closures accepted since the previous update (in the background: by then)
};

class GraphSlam
{
public:
  /// Throws std::invalid_argument (SlamParams::validate) on bad parameters. background: see the file comment.
  explicit GraphSlam(const SlamParams& params, bool background = false);
  ~GraphSlam();

  GraphSlam(const GraphSlam&) = delete;
  GraphSlam& operator=(const GraphSlam&) = delete;

  GraphSlamUpdate update(const ScanInput& scan);
  /// Waits for the background work, then optimises the graph once more if closures came since the last
  /// optimisation. The poses returned by trajectory() are then final.
  void finish();
  /// Offers a loop closure found outside the search (a place recogniser, an operator): the newest scan node's base
  /// pose in finished submap 'submap', given in the SLAM-frame coordinates that submap's cells are placed in (as the
  /// search's matches are). It gets loop_sigma_m / loop_sigma_rad and the closures' robust loss, and a wrong one is
  /// switched off as a searched one is; it is optimised with the next closures (at finish() at the latest).
  /// Returns false, adding nothing, when there is no scan node yet or submap is not a finished submap's id.
  bool addLoopClosure(int submap, const Pose2D& pose);

  /// Clears the map and the graph; the next scan starts a new map at 'pose' (the poses so far are forgotten).
  void reset(const Pose2D& pose);
  /// While paused scans are tracked against the frozen map: no map update, no graph node.
  void setPaused(bool paused)
  {
    front_end_.setPaused(paused);
  }
  /// Map pose of the last scan, as update() returned it.
  Pose2D pose() const
  {
    return pose_;
  }

  /// Map pose of every scan given to update() since the last reset(), at the graph's current optimisation.
  std::vector<Pose2D> trajectory() const;
  /// Map pose of submap 'id''s origin (Submap::origin, a pose in the SLAM frame) at the graph's current
  /// optimisation; throws std::out_of_range for an id the graph has no submap of (since the last reset()).
  Pose2D submapPose(int id) const;
  GraphSlamStats stats() const;
  const HectorSlam& frontEnd() const
  {
    return front_end_;
  }
  /// Occupancy of every submap at its optimised pose, composed on one grid of the finest resolution: per cell the
  /// sum of the submaps' log-odds (cells unknown to every submap stay 0). Limits: the union of the submaps' extents.
  /// The finished submaps are kept summed between calls, each at the pose it had when summed, and moved only when
  /// that pose is more than map_compose_tolerance_cells off its optimised one at some point of the submap. So a call
  /// costs the active submaps, the finished ones that moved, and a copy of the map, not a pass over every submap.
  void composeMap(grid::MapLimits& limits, std::vector<float>& logodds) const;

private:
  struct SubmapEntry
  {
    std::shared_ptr<const Submap> submap;
    int node = -1;                                ///< its node in the graph
    std::unique_ptr<CorrelativeMatcher> matcher;  ///< once finished (never replaced: the search keeps a pointer)
    std::vector<int> scan_nodes;                  ///< the scan nodes inserted into it
    size_t anchor_edge = 0;                       ///< the edge that ties it to one of them (see addNode)
    std::optional<Pose2D> missed_at;  ///< the node pose of its last search when that closed no loop (loop_retry_*)
  };
  struct ScanPose
  {
    int node = -1;     ///< the scan's own node, or the last one before it (-1: none, or before a reset)
    Pose2D from_node;  ///< the front end's motion from that node to the scan
    Pose2D pose;       ///< the map pose until the graph is first optimised (the front end's: map = SLAM frame)
  };
  /// Back-end work, run inside update() or by the background thread.
  struct Job
  {
    enum Kind
    {
      MATCHER,   ///< precompute the search grids of finished submap 'id'
      SEARCH,    ///< search node 'id' in the finished submaps up to 'newest_searchable'
      OPTIMISE,  ///< optimise the graph
    } kind = OPTIMISE;
    int id = -1;
    int newest_searchable = -1;
    std::vector<Eigen::Vector2d> points;  ///< the node's scan (SEARCH)
  };

  /// The finished submaps summed (composeMap), on the submaps' cell lattice, with room to grow.
  struct ComposedMap
  {
    grid::MapLimits limits;
    std::vector<double> sum;        ///< log-odds per cell
    std::vector<uint16_t> known;    ///< finished submaps with a non-zero cell there (0: unknown to all, sum 0)
    std::vector<char> placed;       ///< per submap id: summed in
    std::vector<Pose2D> placed_at;  ///< ... with this SLAM frame -> map transform
    std::vector<Eigen::AlignedBox2d> known_region;  ///< ... its cells that scans reached (SLAM frame)
    int placements = 0;                             ///< GraphSlamStats::map_placements
  };

  // Called with mutex_ held.
  Pose2D mapPose(const ScanPose& s) const;
  /// Grows composed_ to cover 'box' (map frame), then sums in or moves the finished submaps below 'first_active'.
  void updateComposed(int first_active, const std::vector<Pose2D>& to_map, const Eigen::AlignedBox2d& box) const;
  void clearGraph();
  /// True when one of the submap's scans was taken within 'distance' of 'at' (map frame, optimised).
  bool passedNear(const SubmapEntry& e, const Pose2D& at, double distance) const;
  /// Map pose of a SLAM-frame pose, as node 'node' (optimised) and the front end's motion from it place it.
  Pose2D predictFromNode(int node, const Pose2D& local) const;

  // Called without it.
  void addNode(const ScanInput& scan, const SlamUpdateResult& r);
  void submit(Job job);
  void run(const Job& job);
  void buildMatcher(int submap);
  void searchLoops(const Job& job);
  /// Adds a robust closure edge and counts it (called with the mutex held).
  void addClosureEdge(const PoseGraphEdge& edge);
  void optimise();
  void waitIdle();
  /// Queues the matchers of the submaps finished by the last update (finished_).
  void submitMatchers();
  void work();

  SlamParams params_;
  HectorSlam front_end_;
  PoseGraphOptions graph_options_;
  ScanMatcher refine_matcher_;
  // Front-end side, touched by the caller only.
  int nodes_since_search_ = 0;
  std::vector<int> finished_;  ///< submaps the last update finished, whose matchers are not queued yet
  int nodes_since_optimise_ = 0;
  int closures_reported_ = 0;
  Pose2D pose_;

  mutable std::mutex mutex_;  ///< guards everything below
  PoseGraph graph_;
  std::deque<SubmapEntry> submaps_;  ///< by submap id (a deque: entries stay in place as it grows)
  std::vector<Pose2D> node_local_;   ///< front-end pose of each graph node (SLAM frame); submap nodes: their origin
  std::vector<double> node_travel_;  ///< the front end's path length up to each graph node (m)
  int last_closure_node_ = -1;       ///< newest scan node of a closure since the last reset
  std::vector<ScanPose> scans_;
  int last_scan_node_ = -1;
  bool optimised_ = false;                ///< the graph was optimised since the last reset: map and SLAM frame differ
  std::vector<size_t> closure_edges_;     ///< graph edge index of every closure
  std::vector<size_t> pending_closures_;  ///< ... of those not yet optimised
  GraphSlamStats stats_;
  mutable ComposedMap composed_;
  // The background thread.
  bool background_ = false;
  std::condition_variable cv_;
  std::deque<Job> jobs_;
  bool busy_ = false;
  bool stop_ = false;
  std::thread worker_;
};
}  // namespace slam
}  // namespace alandr

#endif  // ALANDR_SLAM_GRAPH_SLAM_H
