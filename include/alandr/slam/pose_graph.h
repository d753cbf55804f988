// SPDX-License-Identifier: BSD-3-Clause
// 2-D pose graph (the back end of a graph SLAM), optimised with Ceres: nodes are robot poses (x, y, theta) in one
// fixed frame, edges are measured relative poses between two nodes (odometry, scan-match loop closures) with an
// information matrix. The graph-SLAM least-squares problem of Grisetti et al., "A Tutorial on Graph-Based SLAM"
// (IEEE ITS Magazine 2010, sec. III-IV), set up as Ceres' examples/slam/pose_graph_2d and cartographer's
// mapping/internal/optimization/optimization_problem_2d.cc do. Steps of optimize(): (1) one parameter block of three
// doubles per node that appears in an edge, seeded with the node's current pose (warm start); fixed nodes are
// constant blocks; (2) one residual per edge, r = L^T e with e = (R(theta_from)^T (t_to - t_from) - t_rel,
// wrap(theta_to - theta_from - theta_rel)), the error in the frame of 'from', and L the Cholesky factor of the
// information (information = L L^T, so |r|^2 = e^T information e = the edge's chi2); the angle is wrapped to
// (-pi, pi] inside the residual, so no manifold is needed and theta may leave (-pi, pi] during the solve; (3) edges
// with robust = true (loop closures) go through a Huber or Cauchy loss on |r|, scaled in units of the whitened
// residual; (4) Levenberg-Marquardt with a sparse normal Cholesky linear solver (SuiteSparse, else Eigen's sparse
// Cholesky, else Accelerate), DENSE_QR when Ceres has no sparse library; (5) the poses are written back, headings
// wrapped to (-pi, pi]; fixed nodes and nodes in no edge are left bit for bit as they were. ROS-free; results are
// returned, never printed (Ceres' logging is silenced); Ceres types stay in the .cpp.
#ifndef ALANDR_SLAM_POSE_GRAPH_H
#define ALANDR_SLAM_POSE_GRAPH_H

#include <Eigen/Core>
#include <string>
#include <vector>

#include "alandr/common/pose2d.h"

namespace alandr
{
namespace slam
{
/// A measured relative pose between two nodes.
struct PoseGraphEdge
{
  int from = 0;
  int to = 0;
  Pose2D relative;  ///< pose of 'to' in the frame of 'from': between(from, to)
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();  ///< of (dx, dy, dtheta) in the frame of 'from'
  bool robust = false;                                        ///< true for loop closures: robust loss applies
};

struct PoseGraphOptions
{
  std::string loss = "huber";  ///< robust loss of edges with robust = true: "huber", "cauchy" or "none"
  double loss_scale = 1.0;     ///< in units of the whitened residual (sqrt of chi2): Huber's delta, Cauchy's a
  int max_iterations = 50;     ///< Levenberg-Marquardt iterations at most
  int threads = 1;             ///< Ceres threads (Jacobian evaluation, linear solver)
  /// "auto": sparse normal Cholesky when Ceres has a sparse library (see the file comment), else "dense_qr";
  /// "sparse_normal_cholesky" (optimize() throws when Ceres has no sparse library) or "dense_qr" force one.
  std::string linear_solver = "auto";
  double function_tolerance = 1e-6;  ///< stop when the cost changes by less than this fraction in a step (Ceres')

  /// Throws std::invalid_argument naming the option and value when a value is unusable.
  void validate() const;
};

struct PoseGraphSummary
{
  bool converged = false;     ///< Ceres reached a tolerance (false: iteration limit or failure, see message)
  int iterations = 0;         ///< Levenberg-Marquardt steps taken (successful + rejected)
  double initial_cost = 0.0;  ///< Ceres' cost 1/2 sum rho(chi2_i) at the start (rho = loss, identity if not robust)
  double final_cost = 0.0;    ///< ... at the end
  double cpu_ms = 0.0;        ///< CPU time of the solve on the calling thread (CLOCK_THREAD_CPUTIME_ID)
  double wall_ms = 0.0;       ///< wall-clock time of the solve (includes the work of threads > 1)
  std::string linear_solver;  ///< the one used: "sparse_normal_cholesky (suite_sparse)", "dense_qr", ... or "none"
  std::string message;        ///< Ceres' termination message, for the caller's log
};

/// Nodes and edges of a 2-D pose graph, and their least-squares optimisation (see the file comment). Copyable: it
/// holds no Ceres state between calls; each optimize() builds its problem from the current poses.
class PoseGraph
{
public:
  /// Adds a node at 'initial' (a pose in the graph's frame; finite). Returns its id: 0, 1, ... in order of addition.
  int addNode(const Pose2D& initial);

  /// Adds an edge. Throws std::invalid_argument on an unknown or equal 'from'/'to', a non-finite relative pose, or an
  /// information that is not finite, not symmetric or not positive semi-definite (a negative eigenvalue).
  void addEdge(const PoseGraphEdge& edge);

  /// A fixed node keeps its pose through optimize(). Node 0 is NOT fixed by default: fix one node per connected part
  /// of the graph, or the solution floats (Levenberg-Marquardt's damping keeps it bounded, not anchored).
  void setFixed(int node, bool fixed = true);
  bool isFixed(int node) const;

  /// Minimises the sum of the (robustified) edge chi2 over the poses of the non-fixed nodes, starting from their
  /// current poses, and stores the result in them. Throws std::invalid_argument when 'options' is unusable.
  PoseGraphSummary optimize(const PoseGraphOptions& options);

  /// The current pose of 'node' (throws std::invalid_argument on an unknown id).
  const Pose2D& pose(int node) const;
  /// Sets the pose of 'node' (e.g. a better initial guess); throws on an unknown id or a non-finite pose.
  void setPose(int node, const Pose2D& pose);

  size_t nodes() const;
  size_t edges() const;
  /// Edge i as added (throws std::invalid_argument when i >= edges()).
  const PoseGraphEdge& edge(size_t i) const;
  /// Whitened squared residual e^T information e of edge i at the current poses, before any robust loss. Compare it
  /// with loss_scale^2 to tell a closure the loss has down-weighted (a rejected one) from an accepted one.
  double edgeChi2(size_t i) const;
  /// An edge switched off stays in the graph (edgeChi2 still answers) but no longer takes part in optimize().
  /// Throws std::invalid_argument when i >= edges().
  void setEdgeEnabled(size_t i, bool enabled);
  bool edgeEnabled(size_t i) const;

private:
  void checkNode(int node, const char* what) const;

  std::vector<Pose2D> poses_;
  std::vector<bool> fixed_;
  std::vector<PoseGraphEdge> edges_;
  std::vector<bool> enabled_;
  std::vector<Eigen::Matrix3d> sqrt_information_;  ///< per edge: S with S^T S = information (S = L^T, LLT)
};
}  // namespace slam
}  // namespace alandr

#endif  // ALANDR_SLAM_POSE_GRAPH_H
