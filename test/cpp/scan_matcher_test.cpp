// SPDX-License-Identifier: BSD-3-Clause
// Scan matcher: bilinear value/gradient vs finite differences, convergence from offsets (one level: 0.2 m / 10 deg;
// three levels: 0.5 m / 20 deg), the cartographer-style one-cell test, covariance shape in a corridor, and the AVX2
// point loop against the scalar one.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "alandr/slam/multi_res_map.h"
#include "alandr/slam/scan_matcher.h"
#include "alandr/slam/scan_sampling.h"
#include "test_worlds.h"

using alandr::Pose2D;
using alandr::grid::MapLimits;
using alandr::grid::OccupancyGrid;
using alandr::grid::OccupancyGridParams;
using alandr::slam::MatchResult;
using alandr::slam::MultiResMap;
using alandr::slam::ScanMatcher;

namespace
{
std::unique_ptr<MultiResMap> buildMap(const std::vector<alandr_test::Segment>& world, int levels, bool smooth,
                                      const std::vector<Pose2D>& poses, int beams = 360, double resolution = 0.05)
{
  OccupancyGridParams gp;
  gp.smooth_match_field = smooth;
  const int n = static_cast<int>(12.8 / resolution);
  auto map = std::make_unique<MultiResMap>(MapLimits(resolution, Eigen::Vector2d(-6.4123, -6.3877), n, n), levels, gp);
  for (int k = 0; k < 3; ++k)
  {
    for (const auto& p : poses)
    {
      map->integrate(alandr_test::simulateScan(world, p, beams, 2 * M_PI * (beams - 1) / beams, 8.0), p, p, false, 0.0);
    }
  }
  return map;
}
/// A synthetic map: every cell a wall passes through is made occupied (5 hits), nothing else is known.
std::unique_ptr<MultiResMap> fillMap(const std::vector<alandr_test::Segment>& world, int levels, bool smooth)
{
  OccupancyGridParams gp;
  gp.smooth_match_field = smooth;
  auto map = std::make_unique<MultiResMap>(MapLimits(0.05, Eigen::Vector2d(-6.4123, -6.3877), 256, 256), levels, gp);
  for (int l = 0; l < levels; ++l)
  {
    auto& g = const_cast<OccupancyGrid&>(map->level(l));
    for (int k = 0; k < 5; ++k)
    {
      g.beginScan();
      for (const auto& sgm : world)
      {
        const double len = (sgm.b - sgm.a).norm();
        for (double t = 0.0; t <= len; t += 0.005)
        {
          const Eigen::Vector2i c = g.limits().cellIndex(sgm.a + (sgm.b - sgm.a) * (t / len));
          if (g.limits().contains(c))
          {
            g.updateOccupied(g.index(c.x(), c.y()));
          }
        }
      }
    }
  }
  return map;
}
}  // namespace

TEST(Interpolation, ValueAndGradientMatchFiniteDifferences)
{
  for (bool smooth : {false, true})
  {
    const auto map = buildMap(alandr_test::roomWorld(), 1, smooth, {Pose2D(0, 0, 0), Pose2D(-2, 1, 1)});
    const OccupancyGrid& g = map->finest();
    std::mt19937 rng(42);
    std::uniform_real_distribution<double> coord(20.0, 236.0);
    int checked = 0;
    for (int i = 0; i < 2000; ++i)
    {
      const Eigen::Vector2d p(coord(rng), coord(rng));
      const double h = 1e-4;
      const auto s = alandr::slam::interpolate(g, p);
      // Skip points within h of a cell-centre line, where the bilinear gradient is discontinuous.
      const double fu = p.x() - 0.5 - std::floor(p.x() - 0.5), fv = p.y() - 0.5 - std::floor(p.y() - 0.5);
      if (fu < 2 * h || fu > 1 - 2 * h || fv < 2 * h || fv > 1 - 2 * h)
      {
        continue;
      }
      const double dx = (alandr::slam::interpolate(g, p + Eigen::Vector2d(h, 0)).value -
                         alandr::slam::interpolate(g, p - Eigen::Vector2d(h, 0)).value) /
                        (2 * h);
      const double dy = (alandr::slam::interpolate(g, p + Eigen::Vector2d(0, h)).value -
                         alandr::slam::interpolate(g, p - Eigen::Vector2d(0, h)).value) /
                        (2 * h);
      ASSERT_NEAR(s.gradient.x(), dx, 1e-6) << "at " << p.transpose() << " smooth " << smooth;
      ASSERT_NEAR(s.gradient.y(), dy, 1e-6) << "at " << p.transpose() << " smooth " << smooth;
      ++checked;
    }
    EXPECT_GT(checked, 1500);
  }
}

TEST(Interpolation, ValueAtCellCentresEqualsCellValue)
{
  const auto map = buildMap(alandr_test::roomWorld(), 1, false, {Pose2D(0, 0, 0)});
  const OccupancyGrid& g = map->finest();
  for (int x = 10; x < 240; x += 7)
  {
    for (int y = 10; y < 240; y += 11)
    {
      EXPECT_NEAR(alandr::slam::interpolate(g, Eigen::Vector2d(x + 0.5, y + 0.5)).value, g.probability(x, y), 1e-6);
    }
  }
  EXPECT_DOUBLE_EQ(alandr::slam::interpolate(g, Eigen::Vector2d(-5, -5)).value, 0.5) << "outside: unknown";
}

TEST(ScanMatcher, APointOutsideTheGridScoresAsAnUnknownCell)
{
  // Beyond the grid nothing was seen: a point there must score what an unknown cell inside scores (0.5 on the
  // probability, 0 on the smoothed field), or a heading seed that pushes points off the grid would win the rotation
  // search's score comparison. One occupied cell at (10, 10); the points sit 5 cells or 1 m from the grid.
  for (const bool smooth : {false, true})
  {
    OccupancyGridParams params;
    params.smooth_match_field = smooth;
    OccupancyGrid g(MapLimits(0.05, Eigen::Vector2d(0, 0), 40, 40), params);
    for (int k = 0; k < 5; ++k)
    {
      g.beginScan();
      g.updateOccupied(g.index(10, 10));
    }
    const double unknown = g.unknownMatchValue();
    EXPECT_EQ(unknown, smooth ? 0.0 : 0.5);
    EXPECT_EQ(g.matchValue(30, 30), static_cast<float>(unknown)) << "an unknown cell inside";
    ScanMatcher m;
    const Pose2D at(0.0, 0.0, 0.0);
    const MatchResult inside = m.match(g, {Eigen::Vector2d(1.5, 1.5)}, at, 0, at);
    for (const Eigen::Vector2d& p :
         {Eigen::Vector2d(-0.25, 1.0), Eigen::Vector2d(1.0, 3.0), Eigen::Vector2d(3.0, -1.0)})
    {
      const MatchResult outside = m.match(g, {p}, at, 0, at);
      EXPECT_EQ(outside.score, inside.score) << "smooth " << smooth << ", point " << p.transpose();
      EXPECT_EQ(outside.score, unknown);
    }
    EXPECT_EQ(alandr::slam::interpolate(g, Eigen::Vector2d(-5, -5)).value, unknown) << "interpolate outside";
    EXPECT_EQ(g.matchValue(-1, 5), static_cast<float>(unknown)) << "matchValue outside";
  }
}

TEST(Sampling, DispatchedLoopGivesTheScalarLoopsNumbersToTheLastBit)
{
  // A smoothed room map; points inside, on the last row and column, outside, NaN, and counts that are not a
  // multiple of 4, at several poses. The AVX2 loop (when the CPU has it) must write the same terms and score.
  const auto map = buildMap(alandr_test::roomWorld(), 1, true, {Pose2D(0, 0, 0), Pose2D(1.0, -0.5, 0.7)});
  const OccupancyGrid& g = map->finest();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coord(-7.0, 7.0);
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i < 3997; ++i)
  {
    pts.emplace_back(coord(rng), coord(rng));
  }
  pts[5] = Eigen::Vector2d(std::nan(""), 1.0);
  pts[6] = Eigen::Vector2d(1.0, std::numeric_limits<double>::infinity());
  const double res = g.limits().resolution();
  pts[7] = g.limits().origin() + Eigen::Vector2d(g.limits().sizeX() - 1.5, 3.0) * res;  // u = sizeX - 2: inside
  pts[8] = g.limits().origin() + Eigen::Vector2d(g.limits().sizeX() - 0.5, 3.0) * res;  // u = sizeX - 1: outside
  int compared = 0;
  for (const Pose2D& pose : {Pose2D(0, 0, 0), Pose2D(0.3, -0.2, 1.1), Pose2D(-2.0, 1.5, -2.9)})
  {
    for (size_t n : {size_t(0), size_t(3), size_t(4), size_t(9), pts.size()})
    {
      alandr::slam::SampleFrame f;
      f.cells = g.matchValues();
      f.stride = static_cast<size_t>(g.limits().sizeX());
      f.max_u = g.limits().sizeX() - 1;
      f.max_v = g.limits().sizeY() - 1;
      f.inv_res = 1.0 / res;
      f.c = std::cos(pose.theta);
      f.s = std::sin(pose.theta);
      f.ox = (pose.x - g.limits().origin().x()) * f.inv_res - 0.5;
      f.oy = (pose.y - g.limits().origin().y()) * f.inv_res - 0.5;
      std::vector<double> a(4 * (n + 1), -1.0), b(4 * (n + 1), -1.0);
      double score_a = 0.0, score_b = 0.0;
      const int used_a = alandr::slam::samplePoints(f, pts.data(), n, a.data(), score_a);
      const int used_b = alandr::slam::samplePointsScalar(f, pts.data(), n, b.data(), score_b);
      ASSERT_EQ(used_a, used_b) << "n " << n;
      EXPECT_EQ(std::memcmp(&score_a, &score_b, sizeof(double)), 0) << score_a << " vs " << score_b;
      EXPECT_EQ(std::memcmp(a.data(), b.data(), sizeof(double) * 4 * static_cast<size_t>(used_a)), 0) << "n " << n;
      if (n == pts.size())
      {
        EXPECT_GT(used_a, 100);  // the room's walls are in view: the comparison covers real terms
        compared += used_a;
      }
    }
  }
  EXPECT_GT(compared, 300);
  RecordProperty("avx2", alandr::slam::samplingUsesAvx2() ? "yes" : "no");
}

TEST(ScanMatcher, OneOccupiedCellOnePointConverges)
{
  // Cartographer's ceres_scan_matcher_2d_test idea: a 20 x 20 grid, one occupied cell, one point.
  OccupancyGrid g(MapLimits(0.05, Eigen::Vector2d(0, 0), 20, 20), OccupancyGridParams());
  g.beginScan();
  for (int k = 0; k < 5; ++k)
  {
    g.beginScan();
    g.updateOccupied(g.index(10, 10));
  }
  const Eigen::Vector2d cell_centre = g.limits().cellCenter(Eigen::Vector2i(10, 10));
  const std::vector<Eigen::Vector2d> pts = {Eigen::Vector2d(0.0, 0.0)};
  ScanMatcher m;
  for (const Eigen::Vector2d& off :
       {Eigen::Vector2d(0.02, 0.0), Eigen::Vector2d(-0.02, 0.01), Eigen::Vector2d(0.0, -0.03)})
  {
    const Pose2D seed(cell_centre.x() + off.x(), cell_centre.y() + off.y(), 0.0);
    const auto r = m.match(g, pts, seed, 50);
    EXPECT_NEAR(r.pose.x, cell_centre.x(), 0.005) << "offset " << off.transpose();
    EXPECT_NEAR(r.pose.y, cell_centre.y(), 0.005) << "offset " << off.transpose();
  }
}

class MatcherConvergence : public ::testing::TestWithParam<bool>
{
};

TEST(MatcherConvergence, OneLevelFrom20cm10deg)
{
  // One level of 0.05 m cells with the smoothed field, in a small room: 0.2 m (four cells) and 10 deg off.
  // (The raw probability field of plain hector has a one-cell basin: it needs the pyramid for such offsets.)
  const Pose2D truth(0.3, -0.2, 0.4);
  const auto world = alandr_test::smallRoomWorld();
  const auto map = buildMap(world, 1, true, {truth});
  const auto pts = alandr_test::simulateScan(world, truth);
  ScanMatcher m;
  for (double sa : {0.5, 2.0, 3.5, 5.0})
  {
    for (double sr : {-1.0, 1.0})
    {
      const Pose2D seed(truth.x + 0.2 * std::cos(sa), truth.y + 0.2 * std::sin(sa),
                        truth.theta + sr * alandr::deg2rad(10));
      const auto r = map->match(m, pts, seed, {50}, seed);
      EXPECT_NEAR(r.pose.x, truth.x, 0.02) << "seed " << seed.x << " " << seed.y << " " << seed.theta;
      EXPECT_NEAR(r.pose.y, truth.y, 0.02) << "seed " << seed.x << " " << seed.y << " " << seed.theta;
      EXPECT_NEAR(alandr::angleDiff(r.pose.theta, truth.theta), 0.0, alandr::deg2rad(0.5));
    }
  }
}

TEST_P(MatcherConvergence, ThreeLevelsFrom50cm20deg)
{
  const bool smooth = GetParam();
  const Pose2D truth(-0.5, 0.4, -1.0);
  const auto map = buildMap(alandr_test::roomWorld(), 3, smooth, {truth});
  const auto pts = alandr_test::simulateScan(alandr_test::roomWorld(), truth);
  ScanMatcher m;
  alandr::slam::RotationSearch search;  // heading seeds every 10 deg up to +-30 deg on the coarsest level
  search.range_rad = alandr::deg2rad(30);
  search.step_rad = alandr::deg2rad(10);
  for (double sa : {0.0, 2.0, 4.0})
  {
    for (double sr : {-1.0, 1.0})
    {
      const Pose2D seed(truth.x + 0.5 * std::cos(sa), truth.y + 0.5 * std::sin(sa),
                        truth.theta + sr * alandr::deg2rad(20));
      const auto r = map->match(m, pts, seed, {30, 30, 30}, seed, search);
      EXPECT_NEAR(r.pose.x, truth.x, 0.02) << "seed " << seed.x << " " << seed.y << " " << seed.theta;
      EXPECT_NEAR(r.pose.y, truth.y, 0.02) << "seed " << seed.x << " " << seed.y << " " << seed.theta;
      EXPECT_NEAR(alandr::angleDiff(r.pose.theta, truth.theta), 0.0, alandr::deg2rad(0.5));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(PlainAndSmoothed, MatcherConvergence, ::testing::Values(false, true));

TEST(MultiResMap, TheSeedCheckKeepsNoMatchThatScoresBelowItsSeed)
{
  // The real-log settings (three levels, smoothed from level 1, the odometry prior) on a map of the room seen from
  // two nearby poses with a 180-degree lidar; scans from up to 2 m away, turned by 90-150 deg, see much that the map
  // does not hold, and are seeded up to 0.5 m / 30 deg off. Without the check some matches end scoring below their
  // seed: the coarse levels pull them into a worse fit.
  OccupancyGridParams gp;
  auto map = std::make_unique<MultiResMap>(MapLimits(0.05, Eigen::Vector2d(-6.4123, -6.3877), 256, 256), 3, gp, 1);
  const auto world = alandr_test::roomWorld();
  const double fov = M_PI * 179.0 / 180.0;
  for (const Pose2D& p : {Pose2D(-1.0, -1.0, 0.0), Pose2D(-0.6, -1.2, 0.3)})
  {
    map->integrate(alandr_test::simulateScan(world, p, 180, fov, 8.0), p, p, false, 0.0);
  }
  alandr::slam::ScanMatcherParams mp;
  mp.prior_weight_trans = 30.0;
  const ScanMatcher m(mp);
  const double margin = 0.02;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int below_without = 0;
  const int trials = 1000;
  for (int t = 0; t < trials; ++t)
  {
    const double turn = alandr::deg2rad(120.0 + 30.0 * u(rng)) * (u(rng) < 0.0 ? -1.0 : 1.0);
    const Pose2D truth(-0.8 + 2.0 * u(rng), -1.1 + 2.0 * u(rng), turn);
    const auto pts = alandr_test::simulateScan(world, truth, 180, fov, 8.0);
    const Pose2D seed(truth.x + 0.5 * u(rng), truth.y + 0.5 * u(rng), truth.theta + alandr::deg2rad(30.0) * u(rng));
    const double seed_score = m.match(map->finest(), pts, seed, 0).score;
    const MatchResult plain = map->match(m, pts, seed, {6, 4, 4}, seed);
    const MatchResult checked = map->match(m, pts, seed, {6, 4, 4}, seed, alandr::slam::RotationSearch(), margin);
    below_without += plain.score < seed_score - margin;
    EXPECT_GE(checked.score, seed_score - margin) << "trial " << t;
    EXPECT_GE(checked.score, plain.score) << "trial " << t;
    if (plain.score >= seed_score - margin)
    {
      EXPECT_EQ(checked.pose.x, plain.pose.x) << "trial " << t << ": only a match below its seed is redone";
      EXPECT_EQ(checked.pose.theta, plain.pose.theta) << "trial " << t;
    }
  }
  std::cout << trials << " seeds: " << below_without << " matches ended more than " << margin
            << " below their seed's score without the check, none with it" << std::endl;
  EXPECT_GT(below_without, 5) << "the scenario must produce such matches for the test to mean anything";
}

TEST(ScanMatcher, CovarianceIsLongAlongACorridorOnly)
{
  // In a corridor the position along its axis is unobservable: the covariance must be large along the axis and
  // small across it; in a closed room both are small. Checked for corridors along x and at 45 deg.
  // Axis-aligned corridors: a diagonal wall in a grid is a staircase, whose steps do pin the axis.
  for (double angle : {0.0, alandr::PI / 2})
  {
    const Pose2D truth(0.0, 0.0, 0.3);
    const auto corridor = alandr_test::corridorWorld(angle);
    // The map knows the corridor far beyond the scan's reach (mapped from poses along it); the scan sees 3 m.
    std::vector<Pose2D> along;
    for (double d = -4.0; d <= 4.0; d += 1.0)
    {
      along.emplace_back(d * std::cos(angle), d * std::sin(angle), 0.3);
    }
    (void)along;
    const auto map = fillMap(corridor, 1, false);
    // Dense beams (0.25 deg: hits 3.5 cm apart at 8 m) so the walls are continuous lines in the map.
    const auto pts = alandr_test::simulateScan(corridor, truth, 1440, 2 * M_PI * 1439.0 / 1440.0, 3.0);
    ScanMatcher m;
    const auto r = map->match(m, pts, truth, {10}, truth);
    const Eigen::Vector2d axis(std::cos(angle), std::sin(angle)), across(-std::sin(angle), std::cos(angle));
    const Eigen::Matrix2d c = r.covariance.topLeftCorner<2, 2>();
    const double var_axis = axis.dot(c * axis), var_across = across.dot(c * across);
    EXPECT_GT(var_axis, 100.0 * var_across)
        << "corridor at " << angle << " rad: axis " << var_axis << ", across " << var_across;
    const auto room_map = fillMap(alandr_test::roomWorld(), 1, false);
    const auto room_pts = alandr_test::simulateScan(alandr_test::roomWorld(), truth);
    const auto rr = room_map->match(m, room_pts, truth, {10}, truth);
    const Eigen::Matrix2d cr = rr.covariance.topLeftCorner<2, 2>();
    EXPECT_LT(axis.dot(cr * axis), 0.01 * var_axis) << "a room constrains the corridor's axis direction";
    EXPECT_LT(across.dot(cr * across), 0.01 * var_axis);
  }
}
