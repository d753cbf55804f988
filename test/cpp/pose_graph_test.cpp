// SPDX-License-Identifier: BSD-3-Clause
// PoseGraph (slam/pose_graph.h): a biased odometry loop around a 10 x 6 m rectangle closed by one loop closure, a
// wrong closure under the robust losses, fixed nodes, warm start, bad input, and a benchmark of Intel's size that
// prints its CPU time (never asserts on it).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "alandr/slam/pose_graph.h"

using alandr::between;
using alandr::compose;
using alandr::deg2rad;
using alandr::PI;
using alandr::Pose2D;
using alandr::slam::PoseGraph;
using alandr::slam::PoseGraphEdge;
using alandr::slam::PoseGraphOptions;
using alandr::slam::PoseGraphSummary;

namespace
{
constexpr double STEP_M = 0.5;
constexpr int LAP_NODES = 64;  // 2 x (10 + 6) m / 0.5 m
// Odometry bias per step: +0.3 deg and +0.3 % (1.8 m off at the end of the lap). The heading bias is what a loop
// closure corrects; a scale bias is not: a uniformly scaled closed loop is still closed, so one closure cannot see it
// (+1.5 % would leave the far corner 0.17 m out whatever the optimiser does).
constexpr double SCALE_BIAS = 0.003;
const double HEADING_BIAS_RAD = deg2rad(0.3);

/// True poses of 'laps' laps counter-clockwise around the 10 x 6 m rectangle from (0, 0, 0), one every 0.5 m; a
/// node on a corner already has the heading of the next side.
std::vector<Pose2D> rectangleTruth(int laps = 1, int extra = 0)
{
  const double lengths[4] = {10.0, 6.0, 10.0, 6.0};
  std::vector<Pose2D> lap;
  double x = 0.0, y = 0.0;
  for (int side = 0; side < 4; ++side)
  {
    const double heading = side * PI / 2.0;
    const int n = static_cast<int>(std::lround(lengths[side] / STEP_M));
    for (int s = 0; s < n; ++s)
    {
      lap.emplace_back(x, y, alandr::normalizeAngle(heading));
      x += STEP_M * std::cos(heading);
      y += STEP_M * std::sin(heading);
    }
  }
  std::vector<Pose2D> truth;
  for (int i = 0; i < laps * LAP_NODES + extra; ++i)
  {
    truth.push_back(lap[static_cast<size_t>(i % LAP_NODES)]);
  }
  return truth;
}

Pose2D biased(const Pose2D& rel)
{
  return Pose2D(rel.x * (1.0 + SCALE_BIAS), rel.y * (1.0 + SCALE_BIAS),
                alandr::normalizeAngle(rel.theta + HEADING_BIAS_RAD));
}

Eigen::Matrix3d information(double sigma_xy_m, double sigma_theta_rad)
{
  return Eigen::Vector3d(1.0 / (sigma_xy_m * sigma_xy_m), 1.0 / (sigma_xy_m * sigma_xy_m),
                         1.0 / (sigma_theta_rad * sigma_theta_rad))
      .asDiagonal();
}

// Odometry 1 cm and 0.29 deg per 0.5 m step (the bias is 1.05 sigma of heading per step), closures 2 cm and 0.29 deg.
// Stiff enough that a closure 3 m off is an outlier: accepting it costs the odometry far more than its chi2.
const Eigen::Matrix3d ODOM_INFO = information(0.01, 0.005);
const Eigen::Matrix3d CLOSURE_INFO = information(0.02, 0.005);

PoseGraphEdge makeEdge(int from, int to, const Pose2D& relative, const Eigen::Matrix3d& info, bool robust)
{
  PoseGraphEdge e;
  e.from = from;
  e.to = to;
  e.relative = relative;
  e.information = info;
  e.robust = robust;
  return e;
}

/// Dead-reckoned nodes 0..n-1 (node 0 at truth[0]) and their biased odometry edges.
PoseGraph odometryGraph(const std::vector<Pose2D>& truth)
{
  PoseGraph graph;
  Pose2D p = truth[0];
  graph.addNode(p);
  for (size_t i = 1; i < truth.size(); ++i)
  {
    const Pose2D odom = biased(between(truth[i - 1], truth[i]));
    p = compose(p, odom);
    const int id = graph.addNode(p);
    graph.addEdge(makeEdge(id - 1, id, odom, ODOM_INFO, false));
  }
  return graph;
}

/// Closure from 'from' to 'to' with the true relative pose (plus 'error' composed onto it).
PoseGraphEdge closure(const std::vector<Pose2D>& truth, int from, int to, const Pose2D& error = Pose2D(),
                      bool robust = true)
{
  const Pose2D rel = compose(between(truth[static_cast<size_t>(from)], truth[static_cast<size_t>(to)]), error);
  return makeEdge(from, to, rel, CLOSURE_INFO, robust);
}

/// The options of the robust tests: Cauchy's scale must make a correct closure's capped cost, a^2/2 log(1 + chi2/a^2),
/// exceed what bending the odometry to it costs. The lap's closure starts at chi2 ~1.3e4 and the lap costs ~25 to
/// bend: scales 1 to 3 reject it (from dead reckoning), 5 accepts it.
PoseGraphOptions cauchy()
{
  PoseGraphOptions o;
  o.loss = "cauchy";
  o.loss_scale = 5.0;
  return o;
}

struct Errors
{
  double rmse_m = 0.0;
  double max_m = 0.0;
};

Errors positionErrors(const PoseGraph& graph, const std::vector<Pose2D>& truth)
{
  Errors e;
  double sum = 0.0;
  for (size_t i = 0; i < truth.size(); ++i)
  {
    const Pose2D& p = graph.pose(static_cast<int>(i));
    const double d = std::hypot(p.x - truth[i].x, p.y - truth[i].y);
    sum += d * d;
    e.max_m = std::max(e.max_m, d);
  }
  e.rmse_m = std::sqrt(sum / static_cast<double>(truth.size()));
  return e;
}

std::string describe(const PoseGraphSummary& s)
{
  char buf[256];
  std::snprintf(buf, sizeof(buf), "converged %d, %d iterations, cost %.4g -> %.4g, %s: %s", s.converged ? 1 : 0,
                s.iterations, s.initial_cost, s.final_cost, s.linear_solver.c_str(), s.message.c_str());
  return buf;
}

void expectThrowNaming(const std::function<void()>& f, const std::string& needle)
{
  try
  {
    f();
    ADD_FAILURE() << "no std::invalid_argument; expected one naming '" << needle << "'";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << "what(): " << e.what();
  }
}
}  // namespace

TEST(PoseGraph, LoopClosureCorrectsBiasedOdometry)
{
  const auto truth = rectangleTruth();
  ASSERT_EQ(truth.size(), static_cast<size_t>(LAP_NODES));
  PoseGraph open = odometryGraph(truth);
  const Pose2D& end = open.pose(LAP_NODES - 1);
  const double end_error = std::hypot(end.x - truth.back().x, end.y - truth.back().y);
  ASSERT_GT(end_error, 1.0) << "the fixture's dead reckoning must be more than 1 m off at the end";

  PoseGraph closed = open;
  closed.addEdge(closure(truth, LAP_NODES - 1, 0, Pose2D(), false));  // known to be right: no robust loss
  closed.setFixed(0);
  const auto s = closed.optimize(PoseGraphOptions());
  ASSERT_TRUE(s.converged) << describe(s);
  const Errors after = positionErrors(closed, truth);
  open.setFixed(0);
  const auto s_open = open.optimize(PoseGraphOptions());
  const Errors without = positionErrors(open, truth);
  std::printf("loop: dead-reckoned end %.3f m off; RMSE %.4f m (max %.4f m) with the closure, %.3f m without; %s\n",
              end_error, after.rmse_m, after.max_m, without.rmse_m, describe(s).c_str());
  EXPECT_LT(after.max_m, 0.1) << describe(s);
  for (int i = 0; i < LAP_NODES; ++i)
  {
    const Pose2D& p = closed.pose(i);
    EXPECT_LT(std::hypot(p.x - truth[static_cast<size_t>(i)].x, p.y - truth[static_cast<size_t>(i)].y), 0.1)
        << "node " << i;
    EXPECT_LT(std::abs(alandr::angleDiff(p.theta, truth[static_cast<size_t>(i)].theta)), deg2rad(1.0)) << "node " << i;
    EXPECT_GT(p.theta, -PI);
    EXPECT_LE(p.theta, PI);
  }
  EXPECT_GT(without.rmse_m, 0.5) << describe(s_open);
  EXPECT_LT(s.final_cost, s.initial_cost);
}

TEST(PoseGraph, DenseQrGivesTheSparseAnswer)
{
  const auto truth = rectangleTruth();
  PoseGraph sparse = odometryGraph(truth);
  sparse.addEdge(closure(truth, LAP_NODES - 1, 0, Pose2D(), false));
  sparse.setFixed(0);
  PoseGraph dense = sparse;
  PoseGraphOptions o;
  const auto s = sparse.optimize(o);
  o.linear_solver = "dense_qr";
  const auto d = dense.optimize(o);
  ASSERT_TRUE(s.converged) << describe(s);
  ASSERT_TRUE(d.converged) << describe(d);
  EXPECT_EQ(d.linear_solver, "dense_qr");
  EXPECT_NE(s.linear_solver.find("sparse"), std::string::npos) << "Debian's Ceres has SuiteSparse: " << s.linear_solver;
  for (int i = 0; i < LAP_NODES; ++i)
  {
    EXPECT_NEAR(sparse.pose(i).x, dense.pose(i).x, 1e-4) << "node " << i;
    EXPECT_NEAR(sparse.pose(i).y, dense.pose(i).y, 1e-4) << "node " << i;
  }
}

TEST(PoseGraph, RobustLossesResistAWrongClosure)
{
  // The loop is closed and optimised first (as the integrator does, warm-starting each solve); then a wrong closure
  // arrives: node 10 is at (5, 0), node 42 at (5, 6) facing back, and it says they are 3 m closer.
  const auto truth = rectangleTruth();
  const int a = 10, b = 42;
  const PoseGraphEdge good = closure(truth, LAP_NODES - 1, 0);
  const PoseGraphEdge wrong = closure(truth, a, b, Pose2D(0.0, -3.0, 0.0));
  PoseGraph closed = odometryGraph(truth);
  closed.addEdge(good);
  closed.setFixed(0);
  PoseGraphOptions plain_options;
  plain_options.loss = "none";
  const auto s_closed = closed.optimize(plain_options);
  ASSERT_TRUE(s_closed.converged) << describe(s_closed);
  const double rmse_good = positionErrors(closed, truth).rmse_m;

  std::map<std::string, double> rmse;
  for (const std::string loss : {"none", "huber", "cauchy"})
  {
    PoseGraph both = closed;
    both.addEdge(wrong);
    PoseGraphOptions o = loss == "cauchy" ? cauchy() : PoseGraphOptions();
    o.loss = loss;
    const auto s = both.optimize(o);
    rmse[loss] = positionErrors(both, truth).rmse_m;
    const double chi2_good = both.edgeChi2(both.edges() - 2), chi2_wrong = both.edgeChi2(both.edges() - 1);
    std::printf("wrong closure, loss %s: RMSE %.4f m (correct closure only %.4f m); chi2 good %.3g, wrong %.3g; %s\n",
                loss.c_str(), rmse[loss], rmse_good, chi2_good, chi2_wrong, describe(s).c_str());
    EXPECT_TRUE(s.converged) << loss << ": " << describe(s);
    if (loss == "cauchy")
    {
      // How the integrator counts rejected closures: chi2 against loss_scale^2 and the 3-dof 99 % bound (11.34).
      EXPECT_LT(chi2_good, 11.34);
      EXPECT_GT(chi2_wrong, 100.0 * o.loss_scale * o.loss_scale);
    }
    else if (loss == "huber")
    {
      EXPECT_GT(chi2_wrong, 100.0);
    }
  }
  // Cauchy's influence falls off beyond its scale: the wrong closure is all but ignored. Huber's is capped but
  // constant (a convex loss): the wrong closure pulls as hard as the good one may, so it still bends the loop,
  // though far less than without a loss.
  EXPECT_LT(rmse["cauchy"], 2.0 * rmse_good);
  EXPECT_LT(rmse["huber"], 0.25 * rmse["none"]);
  EXPECT_GT(rmse["none"], 10.0 * rmse_good);
  EXPECT_GT(rmse["none"], 0.5);

  // From dead reckoning, both closures added at once: Cauchy (scale 5) again ignores the wrong one. Printed too:
  // Cauchy with scale 1 rejects the good closure as well (the pitfall cauchy() explains).
  PoseGraph cold = odometryGraph(truth);
  cold.addEdge(good);
  cold.addEdge(wrong);
  cold.setFixed(0);
  for (const double scale : {5.0, 1.0})
  {
    PoseGraph g = cold;
    PoseGraphOptions o = cauchy();
    o.loss_scale = scale;
    const auto s = g.optimize(o);
    const double r = positionErrors(g, truth).rmse_m;
    std::printf("wrong closure from dead reckoning, cauchy %.0f: RMSE %.4f m; chi2 good %.3g, wrong %.3g; %s\n", scale,
                r, g.edgeChi2(g.edges() - 2), g.edgeChi2(g.edges() - 1), describe(s).c_str());
    if (scale == 5.0)
    {
      EXPECT_TRUE(s.converged) << describe(s);
      EXPECT_LT(r, 2.0 * rmse_good);
      EXPECT_LT(g.edgeChi2(g.edges() - 2), 11.34);
    }
  }
}

TEST(PoseGraph, AnEdgeSwitchedOffTakesNoPart)
{
  // The closed loop with the wrong closure of the test above, which then is switched off: the optimisation gives the
  // poses of the loop without it, to the bit, and the edge's chi2 is still there to read.
  const auto truth = rectangleTruth();
  PoseGraph closed = odometryGraph(truth);
  closed.addEdge(closure(truth, LAP_NODES - 1, 0));
  closed.setFixed(0);
  PoseGraph with_wrong = closed;
  closed.optimize(PoseGraphOptions());
  with_wrong.addEdge(closure(truth, 10, 42, Pose2D(0.0, -3.0, 0.0)));
  EXPECT_TRUE(with_wrong.edgeEnabled(with_wrong.edges() - 1));
  with_wrong.setEdgeEnabled(with_wrong.edges() - 1, false);
  EXPECT_FALSE(with_wrong.edgeEnabled(with_wrong.edges() - 1));
  with_wrong.optimize(PoseGraphOptions());
  for (size_t i = 0; i < closed.nodes(); ++i)
  {
    EXPECT_EQ(with_wrong.pose(static_cast<int>(i)).x, closed.pose(static_cast<int>(i)).x) << "node " << i;
    EXPECT_EQ(with_wrong.pose(static_cast<int>(i)).y, closed.pose(static_cast<int>(i)).y) << "node " << i;
  }
  EXPECT_GT(with_wrong.edgeChi2(with_wrong.edges() - 1), 100.0) << "3 m off at 0.05 m";
  expectThrowNaming([&] { with_wrong.setEdgeEnabled(with_wrong.edges(), false); }, "unknown edge");
}

TEST(PoseGraph, FixedNodesDoNotMove)
{
  const auto truth = rectangleTruth();
  PoseGraph graph = odometryGraph(truth);
  graph.addEdge(closure(truth, LAP_NODES - 1, 0));
  // A node with an unwrapped heading and a wrong (dead-reckoned) pose, fixed: kept bit for bit.
  graph.setPose(30, Pose2D(graph.pose(30).x, graph.pose(30).y, graph.pose(30).theta + 2.0 * PI));
  const Pose2D p0 = graph.pose(0), p30 = graph.pose(30);
  graph.setFixed(0);
  graph.setFixed(30);
  EXPECT_TRUE(graph.isFixed(30));
  EXPECT_FALSE(graph.isFixed(31));
  const int lonely = graph.addNode(Pose2D(1.0, 2.0, 7.0));  // in no edge: untouched too
  const PoseGraph before = graph;
  const auto s = graph.optimize(PoseGraphOptions());
  ASSERT_TRUE(s.converged) << describe(s);
  EXPECT_EQ(graph.pose(0).x, p0.x);
  EXPECT_EQ(graph.pose(0).y, p0.y);
  EXPECT_EQ(graph.pose(0).theta, p0.theta);
  EXPECT_EQ(graph.pose(30).x, p30.x);
  EXPECT_EQ(graph.pose(30).y, p30.y);
  EXPECT_EQ(graph.pose(30).theta, p30.theta);
  EXPECT_EQ(graph.pose(lonely).theta, 7.0);
  double moved = 0.0;
  for (int i = 0; i < LAP_NODES; ++i)
  {
    moved = std::max(moved, std::hypot(graph.pose(i).x - before.pose(i).x, graph.pose(i).y - before.pose(i).y));
  }
  EXPECT_GT(moved, 0.1) << "the free nodes must have moved";

  // Everything fixed: nothing to solve, nothing moves, and the cost is reported.
  PoseGraph all = graph;
  for (size_t i = 0; i < all.nodes(); ++i)
  {
    all.setFixed(static_cast<int>(i));
  }
  const auto s_all = all.optimize(PoseGraphOptions());
  EXPECT_TRUE(s_all.converged);
  EXPECT_EQ(s_all.iterations, 0);
  EXPECT_GT(s_all.final_cost, 0.0);
  EXPECT_EQ(all.pose(31).x, graph.pose(31).x);
}

TEST(PoseGraph, WarmStartAfterAddingNodes)
{
  const auto truth = rectangleTruth(1, 10);  // one lap and 10 nodes of a second
  const std::vector<Pose2D> lap(truth.begin(), truth.begin() + LAP_NODES);
  const int last = static_cast<int>(truth.size()) - 1;
  PoseGraphOptions o;
  o.loss = "none";  // the warm start alone; with a non-convex loss cold and warm may end in different minima

  // Warm: the first lap, optimised; then 10 nodes dead-reckoned from the optimised end, and a second closure.
  PoseGraph warm = odometryGraph(lap);
  warm.addEdge(closure(truth, LAP_NODES - 1, 0));
  warm.setFixed(0);
  const auto s1 = warm.optimize(o);
  ASSERT_TRUE(s1.converged) << describe(s1);
  for (int i = LAP_NODES; i <= last; ++i)
  {
    const Pose2D odom = biased(between(truth[static_cast<size_t>(i - 1)], truth[static_cast<size_t>(i)]));
    const int id = warm.addNode(compose(warm.pose(i - 1), odom));
    ASSERT_EQ(id, i);
    warm.addEdge(makeEdge(i - 1, i, odom, ODOM_INFO, false));
  }
  warm.addEdge(closure(truth, last, last - LAP_NODES));
  const auto s_warm = warm.optimize(o);

  // Cold: the same graph, every node dead-reckoned from node 0.
  PoseGraph cold = odometryGraph(truth);
  cold.addEdge(closure(truth, LAP_NODES - 1, 0));
  cold.addEdge(closure(truth, last, last - LAP_NODES));
  cold.setFixed(0);
  const auto s_cold = cold.optimize(o);
  ASSERT_EQ(warm.edges(), cold.edges());
  std::printf("warm start: %d iterations (cold %d); cpu %.2f ms (cold %.2f ms)\n", s_warm.iterations, s_cold.iterations,
              s_warm.cpu_ms, s_cold.cpu_ms);
  EXPECT_TRUE(s_warm.converged) << describe(s_warm);
  EXPECT_TRUE(s_cold.converged) << describe(s_cold);
  EXPECT_LT(s_warm.iterations, s_cold.iterations) << describe(s_warm) << " / " << describe(s_cold);
  double max_diff = 0.0;
  for (int i = 0; i <= last; ++i)
  {
    max_diff = std::max(max_diff, std::hypot(warm.pose(i).x - cold.pose(i).x, warm.pose(i).y - cold.pose(i).y));
  }
  EXPECT_LT(max_diff, 1e-3) << "warm and cold starts must reach the same poses";
}

TEST(PoseGraph, BadInputThrowsNamingTheProblem)
{
  PoseGraph graph;
  graph.addNode(Pose2D());
  graph.addNode(Pose2D(1.0, 0.0, 0.0));
  const PoseGraphEdge ok = makeEdge(0, 1, Pose2D(1.0, 0.0, 0.0), ODOM_INFO, false);

  PoseGraphEdge e = ok;
  e.to = 5;
  expectThrowNaming([&] { graph.addEdge(e); }, "unknown node 5");
  e = ok;
  e.from = -1;
  expectThrowNaming([&] { graph.addEdge(e); }, "unknown node -1");
  e = ok;
  e.to = 0;
  expectThrowNaming([&] { graph.addEdge(e); }, "itself");
  e = ok;
  e.information(2, 2) = std::nan("");
  expectThrowNaming([&] { graph.addEdge(e); }, "non-finite");
  e = ok;
  e.information = Eigen::Vector3d(1.0, 1.0, -1.0).asDiagonal();
  expectThrowNaming([&] { graph.addEdge(e); }, "negative eigenvalue");
  e = ok;
  e.information.topLeftCorner<2, 2>() << 1.0, 5.0, 5.0, 1.0;  // symmetric, positive diagonal, eigenvalues 6 and -4
  expectThrowNaming([&] { graph.addEdge(e); }, "negative eigenvalue");
  e = ok;
  e.information(0, 1) = 1.0;
  expectThrowNaming([&] { graph.addEdge(e); }, "not symmetric");
  e = ok;
  e.relative.theta = std::nan("");
  expectThrowNaming([&] { graph.addEdge(e); }, "relative pose is not finite");
  EXPECT_EQ(graph.edges(), 0u) << "a rejected edge is not added";

  // A singular but positive semi-definite information (heading not measured) is accepted.
  e = ok;
  e.information(2, 2) = 0.0;
  EXPECT_NO_THROW(graph.addEdge(e));
  EXPECT_EQ(graph.edges(), 1u);

  expectThrowNaming([&] { graph.addNode(Pose2D(0.0, std::nan(""), 0.0)); }, "not finite");
  expectThrowNaming([&] { graph.pose(2); }, "unknown node 2");
  expectThrowNaming([&] { graph.setFixed(7); }, "unknown node 7");
  expectThrowNaming([&] { graph.edge(3); }, "unknown edge 3");
  expectThrowNaming([&] { graph.edgeChi2(3); }, "unknown edge 3");

  PoseGraphOptions o;
  o.loss = "tukey";
  expectThrowNaming([&] { graph.optimize(o); }, "loss = \"tukey\"");
  o = PoseGraphOptions();
  o.loss_scale = 0.0;
  expectThrowNaming([&] { o.validate(); }, "loss_scale = 0");
  o = PoseGraphOptions();
  o.max_iterations = 0;
  expectThrowNaming([&] { o.validate(); }, "max_iterations = 0");
  o = PoseGraphOptions();
  o.threads = 0;
  expectThrowNaming([&] { o.validate(); }, "threads = 0");
  o = PoseGraphOptions();
  o.linear_solver = "cholmod";
  expectThrowNaming([&] { o.validate(); }, "linear_solver = \"cholmod\"");
  EXPECT_NO_THROW(PoseGraphOptions().validate());
}

TEST(PoseGraph, EmptyGraphOptimizes)
{
  PoseGraph graph;
  graph.addNode(Pose2D(1.0, 2.0, 3.0));
  const auto s = graph.optimize(PoseGraphOptions());
  EXPECT_TRUE(s.converged);
  EXPECT_EQ(s.iterations, 0);
  EXPECT_EQ(graph.pose(0).x, 1.0);
}

TEST(PoseGraph, EdgeChi2IsTheWhitenedSquaredError)
{
  PoseGraph graph;
  graph.addNode(Pose2D(0.0, 0.0, PI / 2.0));
  graph.addNode(Pose2D(0.0, 1.0, -PI + 0.05));  // 1 m ahead of node 0, turned by 0.55 pi + 2 pi wrap
  Eigen::Matrix3d info;
  info << 4.0, 1.0, 0.0, 1.0, 9.0, 0.0, 0.0, 0.0, 100.0;
  graph.addEdge(makeEdge(0, 1, Pose2D(0.9, 0.2, PI / 2.0), info, false));
  // e = (1 - 0.9, 0 - 0.2, wrap(-pi + 0.05 - pi/2 - pi/2)) = (0.1, -0.2, 0.05).
  const Eigen::Vector3d e(0.1, -0.2, 0.05);
  EXPECT_NEAR(graph.edgeChi2(0), e.dot(info * e), 1e-12);
}

TEST(PoseGraph, BenchmarkIntelSizedGraph)
{
  // 1,000 nodes on laps of the rectangle with noisy odometry (1 cm and 0.2 deg per step, no bias: the heading bias of
  // the other tests would turn 300 deg over 1,000 steps); 999 odometry edges and 100 closures between nodes of
  // different laps at the same place (relative pose with 2 cm / 0.3 deg noise). Prints, never asserts on time.
  const int n = 1000;
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 1.0);
  const auto truth = rectangleTruth(n / LAP_NODES, n % LAP_NODES);
  ASSERT_EQ(truth.size(), static_cast<size_t>(n));
  PoseGraph graph;
  Pose2D p = truth[0];
  graph.addNode(p);
  for (int i = 1; i < n; ++i)
  {
    Pose2D odom = between(truth[static_cast<size_t>(i - 1)], truth[static_cast<size_t>(i)]);
    odom = Pose2D(odom.x + 0.01 * noise(rng), odom.y + 0.01 * noise(rng), odom.theta + deg2rad(0.2) * noise(rng));
    p = compose(p, odom);
    graph.addNode(p);
    graph.addEdge(makeEdge(i - 1, i, odom, ODOM_INFO, false));
  }
  std::uniform_int_distribution<int> pick(LAP_NODES, n - 1);
  std::set<std::pair<int, int>> pairs;
  while (pairs.size() < 100)
  {
    const int to = pick(rng);
    const int laps_back = std::uniform_int_distribution<int>(1, to / LAP_NODES)(rng);
    pairs.insert({to, to - laps_back * LAP_NODES});
  }
  for (const auto& [from, to] : pairs)
  {
    graph.addEdge(closure(truth, from, to, Pose2D(0.02 * noise(rng), 0.02 * noise(rng), deg2rad(0.3) * noise(rng))));
  }
  graph.setFixed(0);
  const double rmse_before = positionErrors(graph, truth).rmse_m;
  std::printf("benchmark: %zu nodes, %zu edges (%d odometry, %zu closures); dead-reckoned RMSE %.2f m\n", graph.nodes(),
              graph.edges(), n - 1, pairs.size(), rmse_before);
  struct Run
  {
    const char* solver;
    int threads;
    const char* loss;
    double scale;
  };
  for (const Run run :
       {Run{"auto", 1, "huber", 1.0}, Run{"auto", 2, "huber", 1.0}, Run{"sparse_schur", 1, "huber", 1.0},
        Run{"auto", 1, "cauchy", 5.0}, Run{"auto", 1, "none", 1.0}})
  {
    PoseGraph g = graph;
    PoseGraphOptions o;
    o.linear_solver = run.solver;
    o.threads = run.threads;
    o.loss = run.loss;
    o.loss_scale = run.scale;
    const auto s = g.optimize(o);
    const double rmse = positionErrors(g, truth).rmse_m;
    std::printf(
        "benchmark: %s, %d thread(s), loss %s %.0f: cpu %.1f ms, wall %.1f ms, %d iterations, "
        "cost %.4g -> %.4g, RMSE %.3f m\n",
        s.linear_solver.c_str(), run.threads, run.loss, run.scale, s.cpu_ms, s.wall_ms, s.iterations, s.initial_cost,
        s.final_cost, rmse);
    EXPECT_TRUE(s.converged) << describe(s);
    EXPECT_LT(rmse, 0.1 * rmse_before);
  }
  // DENSE_QR (the fallback without a sparse library) on the first 200 nodes only: its cost grows as n^3.
  PoseGraph small;
  for (int i = 0; i < 200; ++i)
  {
    small.addNode(graph.pose(i));
  }
  for (size_t i = 0; i < graph.edges(); ++i)
  {
    if (graph.edge(i).from < 200 && graph.edge(i).to < 200)
    {
      small.addEdge(graph.edge(i));
    }
  }
  small.setFixed(0);
  for (const char* solver : {"auto", "dense_qr"})
  {
    PoseGraph g = small;
    PoseGraphOptions o;
    o.linear_solver = solver;
    const auto s = g.optimize(o);
    std::printf("benchmark: %zu nodes, %zu edges, %s: cpu %.1f ms, %d iterations\n", g.nodes(), g.edges(),
                s.linear_solver.c_str(), s.cpu_ms, s.iterations);
    EXPECT_TRUE(s.converged) << describe(s);
  }
}
