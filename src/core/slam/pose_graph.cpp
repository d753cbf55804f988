// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/slam/pose_graph.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <array>
#include <chrono>
#include <cmath>
#include <memory>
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
template <typename T>
[[noreturn]] void throwOption(const char* name, const T& value, const char* rule)
{
  throwBadParam("pose graph option", name, value, rule);
}

std::string edgeName(int from, int to)
{
  std::ostringstream ss;
  ss << "pose graph edge " << from << " -> " << to;
  return ss.str();
}

/// Wraps to (-pi, pi] for doubles and Ceres Jets alike: a - 2 pi k with k = ceil((a - pi) / 2 pi). The derivative is
/// 1 (ceil of a Jet has zero derivative), which is why no angle manifold is needed.
template <typename T>
T wrapAngle(const T& a)
{
  using std::ceil;
  return a - T(2.0 * PI) * ceil((a - T(PI)) / T(2.0 * PI));
}

/// Residual of one edge (Grisetti et al. 2010, eq. 30 with the error in the frame of 'from', as Ceres'
/// pose_graph_2d): r = S e, e = (R(theta_a)^T (t_b - t_a) - t_ab, wrap(theta_b - theta_a - theta_ab)),
/// S^T S = information.
class EdgeResidual
{
public:
  EdgeResidual(const Pose2D& relative, const Eigen::Matrix3d& sqrt_information)
      : relative_(relative), sqrt_information_(sqrt_information)
  {
  }

  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const
  {
    using std::cos;
    using std::sin;
    const T c = cos(a[2]), s = sin(a[2]);
    const T dx = b[0] - a[0], dy = b[1] - a[1];
    const T e[3] = {c * dx + s * dy - T(relative_.x), -s * dx + c * dy - T(relative_.y),
                    wrapAngle(b[2] - a[2] - T(relative_.theta))};
    for (int i = 0; i < 3; ++i)
    {
      r[i] = T(sqrt_information_(i, 0)) * e[0] + T(sqrt_information_(i, 1)) * e[1] + T(sqrt_information_(i, 2)) * e[2];
    }
    return true;
  }

private:
  Pose2D relative_;
  Eigen::Matrix3d sqrt_information_;
};

bool finitePose(const Pose2D& p)
{
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta);
}

const char* libraryName(ceres::SparseLinearAlgebraLibraryType library)
{
  switch (library)
  {
    case ceres::SUITE_SPARSE:
      return "suite_sparse";
    case ceres::EIGEN_SPARSE:
      return "eigen_sparse";
    case ceres::ACCELERATE_SPARSE:
      return "accelerate_sparse";
    default:
      return "other";
  }
}

/// The sparse library Ceres was built with, in order of preference: SuiteSparse's CHOLMOD (supernodal, the fastest
/// on pose graphs), Eigen's simplicial Cholesky, Apple's Accelerate. False when there is none.
bool sparseLibrary(ceres::SparseLinearAlgebraLibraryType* library)
{
  for (const auto candidate : {ceres::SUITE_SPARSE, ceres::EIGEN_SPARSE, ceres::ACCELERATE_SPARSE})
  {
    if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(candidate))
    {
      *library = candidate;
      return true;
    }
  }
  return false;
}

/// Sets the linear solver of 'options' as PoseGraphOptions::linear_solver asks; returns its name for the summary.
std::string chooseLinearSolver(const std::string& wanted, ceres::Solver::Options* options)
{
  ceres::SparseLinearAlgebraLibraryType library = ceres::SUITE_SPARSE;
  const bool sparse = sparseLibrary(&library);
  if (wanted == "dense_qr" || (wanted == "auto" && !sparse))
  {
    options->linear_solver_type = ceres::DENSE_QR;
    return "dense_qr";
  }
  if (!sparse)
  {
    throwOption("linear_solver", wanted, "this Ceres has no sparse linear algebra library (use auto or dense_qr)");
  }
  options->sparse_linear_algebra_library_type = library;
  options->linear_solver_type = wanted == "sparse_schur" ? ceres::SPARSE_SCHUR : ceres::SPARSE_NORMAL_CHOLESKY;
  return (wanted == "sparse_schur" ? std::string("sparse_schur (") : std::string("sparse_normal_cholesky (")) +
         libraryName(library) + ")";
}
}  // namespace

void PoseGraphOptions::validate() const
{
  if (loss != "huber" && loss != "cauchy" && loss != "none")
  {
    throwOption("loss", "\"" + loss + "\"", "must be \"huber\", \"cauchy\" or \"none\"");
  }
  if (!(loss_scale > 0.0) || !std::isfinite(loss_scale))
  {
    throwOption("loss_scale", loss_scale, "must be finite and > 0");
  }
  if (max_iterations < 1)
  {
    throwOption("max_iterations", max_iterations, "must be >= 1");
  }
  if (threads < 1)
  {
    throwOption("threads", threads, "must be >= 1");
  }
  if (linear_solver != "auto" && linear_solver != "sparse_normal_cholesky" && linear_solver != "sparse_schur" &&
      linear_solver != "dense_qr")
  {
    throwOption("linear_solver", "\"" + linear_solver + "\"",
                "must be \"auto\", \"sparse_normal_cholesky\", \"sparse_schur\" or \"dense_qr\"");
  }
  if (!(function_tolerance > 0.0) || !(function_tolerance < 1.0))
  {
    throwOption("function_tolerance", function_tolerance, "must be in (0, 1)");
  }
}

int PoseGraph::addNode(const Pose2D& initial)
{
  if (!finitePose(initial))
  {
    std::ostringstream ss;
    ss << "pose graph node " << poses_.size() << ": initial pose (" << initial.x << ", " << initial.y << ", "
       << initial.theta << ") is not finite";
    throw std::invalid_argument(ss.str());
  }
  poses_.push_back(initial);
  fixed_.push_back(false);
  return static_cast<int>(poses_.size()) - 1;
}

void PoseGraph::checkNode(int node, const char* what) const
{
  if (node < 0 || static_cast<size_t>(node) >= poses_.size())
  {
    std::ostringstream ss;
    ss << what << ": unknown node " << node << " (the graph has " << poses_.size() << " nodes)";
    throw std::invalid_argument(ss.str());
  }
}

void PoseGraph::addEdge(const PoseGraphEdge& edge)
{
  const std::string name = edgeName(edge.from, edge.to);
  checkNode(edge.from, name.c_str());
  checkNode(edge.to, name.c_str());
  if (edge.from == edge.to)
  {
    throw std::invalid_argument(name + ": joins a node to itself");
  }
  if (!finitePose(edge.relative))
  {
    throw std::invalid_argument(name + ": relative pose is not finite");
  }
  const Eigen::Matrix3d& info = edge.information;
  if (!info.allFinite())
  {
    throw std::invalid_argument(name + ": information has a non-finite entry (NaN or inf)");
  }
  const double size = info.cwiseAbs().maxCoeff();
  if ((info - info.transpose()).cwiseAbs().maxCoeff() > 1e-9 * size)
  {
    throw std::invalid_argument(name + ": information is not symmetric");
  }
  const Eigen::Matrix3d symmetric = 0.5 * (info + info.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(symmetric);
  const Eigen::Vector3d lambda = eigen.eigenvalues();  // ascending
  if (lambda(0) < -1e-12 * std::max(lambda(2), 0.0) || (lambda(0) < 0.0 && lambda(2) <= 0.0))
  {
    std::ostringstream ss;
    ss << name << ": information has a negative eigenvalue (" << lambda(0) << "): not positive semi-definite";
    throw std::invalid_argument(ss.str());
  }
  // Whitening S with S^T S = information: S = L^T of the Cholesky factor (information = L L^T); a singular
  // information (a direction not measured) has no Cholesky factor and takes S = sqrt(Lambda) V^T instead.
  Eigen::Matrix3d sqrt_information;
  const Eigen::LLT<Eigen::Matrix3d> llt(symmetric);
  if (llt.info() == Eigen::Success)
  {
    sqrt_information = llt.matrixL().transpose();
  }
  else
  {
    sqrt_information = lambda.cwiseMax(0.0).cwiseSqrt().asDiagonal() * eigen.eigenvectors().transpose();
  }
  edges_.push_back(edge);
  enabled_.push_back(true);
  sqrt_information_.push_back(sqrt_information);
}

void PoseGraph::setFixed(int node, bool fixed)
{
  checkNode(node, "PoseGraph::setFixed");
  fixed_[static_cast<size_t>(node)] = fixed;
}

bool PoseGraph::isFixed(int node) const
{
  checkNode(node, "PoseGraph::isFixed");
  return fixed_[static_cast<size_t>(node)];
}

const Pose2D& PoseGraph::pose(int node) const
{
  checkNode(node, "PoseGraph::pose");
  return poses_[static_cast<size_t>(node)];
}

void PoseGraph::setPose(int node, const Pose2D& pose)
{
  checkNode(node, "PoseGraph::setPose");
  if (!finitePose(pose))
  {
    std::ostringstream ss;
    ss << "PoseGraph::setPose: pose of node " << node << " is not finite";
    throw std::invalid_argument(ss.str());
  }
  poses_[static_cast<size_t>(node)] = pose;
}

size_t PoseGraph::nodes() const
{
  return poses_.size();
}

size_t PoseGraph::edges() const
{
  return edges_.size();
}

void PoseGraph::setEdgeEnabled(size_t i, bool enabled)
{
  edge(i);  // throws on an unknown edge
  enabled_[i] = enabled;
}

bool PoseGraph::edgeEnabled(size_t i) const
{
  edge(i);
  return enabled_[i];
}

const PoseGraphEdge& PoseGraph::edge(size_t i) const
{
  if (i >= edges_.size())
  {
    std::ostringstream ss;
    ss << "PoseGraph::edge: unknown edge " << i << " (the graph has " << edges_.size() << " edges)";
    throw std::invalid_argument(ss.str());
  }
  return edges_[i];
}

double PoseGraph::edgeChi2(size_t i) const
{
  const PoseGraphEdge& e = edge(i);
  const Pose2D& a = poses_[static_cast<size_t>(e.from)];
  const Pose2D& b = poses_[static_cast<size_t>(e.to)];
  const double pa[3] = {a.x, a.y, a.theta}, pb[3] = {b.x, b.y, b.theta};
  double r[3];
  EdgeResidual(e.relative, sqrt_information_[i])(pa, pb, r);
  return r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
}

PoseGraphSummary PoseGraph::optimize(const PoseGraphOptions& options)
{
  options.validate();
  PoseGraphSummary summary;

  ceres::Solver::Options solver_options;
  summary.linear_solver = chooseLinearSolver(options.linear_solver, &solver_options);
  solver_options.minimizer_type = ceres::TRUST_REGION;
  solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = options.threads;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.minimizer_progress_to_stdout = false;
  solver_options.logging_type = ceres::SILENT;

  // The loss is shared by the robust edges and owned here; the cost functions are owned by the problem.
  std::unique_ptr<ceres::LossFunction> loss;
  if (options.loss == "huber")
  {
    loss = std::make_unique<ceres::HuberLoss>(options.loss_scale);
  }
  else if (options.loss == "cauchy")
  {
    loss = std::make_unique<ceres::CauchyLoss>(options.loss_scale);
  }
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);

  std::vector<std::array<double, 3>> parameters(poses_.size());
  std::vector<bool> in_problem(poses_.size(), false);
  for (size_t i = 0; i < poses_.size(); ++i)
  {
    parameters[i] = {poses_[i].x, poses_[i].y, poses_[i].theta};
  }
  for (size_t i = 0; i < edges_.size(); ++i)
  {
    if (!enabled_[i])
    {
      continue;
    }
    const PoseGraphEdge& e = edges_[i];
    auto* cost =
        new ceres::AutoDiffCostFunction<EdgeResidual, 3, 3, 3>(new EdgeResidual(e.relative, sqrt_information_[i]));
    problem.AddResidualBlock(cost, e.robust ? loss.get() : nullptr, parameters[static_cast<size_t>(e.from)].data(),
                             parameters[static_cast<size_t>(e.to)].data());
    in_problem[static_cast<size_t>(e.from)] = in_problem[static_cast<size_t>(e.to)] = true;
  }
  size_t free_nodes = 0;
  for (size_t i = 0; i < poses_.size(); ++i)
  {
    if (!in_problem[i])
    {
      continue;
    }
    if (fixed_[i])
    {
      problem.SetParameterBlockConstant(parameters[i].data());
    }
    else
    {
      ++free_nodes;
    }
  }
  if (free_nodes == 0)
  {
    // Nothing to move (no edge, or every node of an edge fixed): report the cost as it is.
    double cost = 0.0;
    if (!edges_.empty())
    {
      problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
    }
    summary.converged = true;
    summary.initial_cost = summary.final_cost = cost;
    summary.linear_solver = "none";
    summary.message = edges_.empty() ? "no edges" : "no free node in any edge";
    return summary;
  }

  ceres::Solver::Summary ceres_summary;
  const double cpu0 = 1e3 * threadCpuSeconds();
  const auto wall0 = std::chrono::steady_clock::now();
  ceres::Solve(solver_options, &problem, &ceres_summary);
  summary.cpu_ms = 1e3 * threadCpuSeconds() - cpu0;
  summary.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0).count();

  summary.converged = ceres_summary.termination_type == ceres::CONVERGENCE;
  summary.iterations = ceres_summary.num_successful_steps + ceres_summary.num_unsuccessful_steps;
  summary.initial_cost = ceres_summary.initial_cost;
  summary.final_cost = ceres_summary.final_cost;
  summary.message = ceres_summary.message;
  if (ceres_summary.termination_type == ceres::FAILURE)
  {
    return summary;  // the poses stay as they were
  }
  for (size_t i = 0; i < poses_.size(); ++i)
  {
    const auto& p = parameters[i];
    if (in_problem[i] && !fixed_[i] && std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))
    {
      poses_[i] = Pose2D(p[0], p[1], normalizeAngle(p[2]));
    }
  }
  return summary;
}
}  // namespace slam
}  // namespace alandr
