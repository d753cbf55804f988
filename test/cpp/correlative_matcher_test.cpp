// SPDX-License-Identifier: BSD-3-Clause
// CorrelativeMatcher (branch-and-bound correlative matching): a scan found from an offset seed in a synthetic room,
// exactness against an exhaustive search of the same lattice on random seeds (and the pruning it saves), a scan of
// another room rejected by min_score, global search in a larger asymmetric map, bad params, and a benchmark that
// prints precomputation and match times (CPU) for a 400 x 400 map.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <iostream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "alandr/slam/correlative_matcher.h"
#include "test_worlds.h"

using alandr::Pose2D;
using alandr::grid::MapLimits;
using alandr::grid::OccupancyGrid;
using alandr::grid::OccupancyGridParams;
using alandr::slam::CorrelativeMatch;
using alandr::slam::CorrelativeMatcher;
using alandr::slam::CorrelativeMatcherParams;
using alandr_test::Segment;

namespace
{
const double RES = 0.05;

/// A map made with known poses: each pose's scan integrated 'repeats' times (walls well above 0.5, free space
/// well below).
std::unique_ptr<OccupancyGrid> mapWorld(const std::vector<Segment>& world, const MapLimits& limits,
                                        const std::vector<Pose2D>& poses, int repeats = 3)
{
  auto grid = std::make_unique<OccupancyGrid>(limits, OccupancyGridParams());
  for (int r = 0; r < repeats; ++r)
  {
    for (const Pose2D& pose : poses)
    {
      grid->beginScan();
      const Eigen::Vector2d from = limits.worldToMap(Eigen::Vector2d(pose.x, pose.y));
      for (const Eigen::Vector2d& p : alandr_test::simulateScan(world, pose))
      {
        grid->integrateRay(from, limits.worldToMap(alandr::transformPoint(pose, p)), true);
      }
    }
  }
  return grid;
}

/// Distance from p to the nearest wall.
double clearance(const std::vector<Segment>& world, const Eigen::Vector2d& p)
{
  double d = std::numeric_limits<double>::infinity();
  for (const Segment& s : world)
  {
    const Eigen::Vector2d e = s.b - s.a;
    const double t = std::min(1.0, std::max(0.0, (p - s.a).dot(e) / e.squaredNorm()));
    d = std::min(d, (s.a + t * e - p).norm());
  }
  return d;
}

/// The room of test_worlds.h (10 m x 8 m, three obstacles), mapped from eight poses on a 12 m x 10 m grid.
std::unique_ptr<OccupancyGrid> roomMap()
{
  const std::vector<Pose2D> poses = {{-3.5, -3.0, 0.0}, {3.5, -3.0, 0.0},  {3.5, 3.0, 0.0}, {-3.5, 3.0, 0.0},
                                     {0.0, 0.0, 0.0},   {-1.0, -2.0, 0.0}, {2.5, 0.0, 0.0}, {-3.5, 0.5, 0.0}};
  return mapWorld(alandr_test::roomWorld(), MapLimits(RES, Eigen::Vector2d(-6.0, -5.0), 240, 200), poses);
}

/// A 20 m x 15 m floor with a partition, a long wall, boxes and a slanted wall, nothing symmetric.
std::vector<Segment> floorWorld()
{
  std::vector<Segment> w;
  alandr_test::addBox(w, -10.0, -7.5, 10.0, 7.5);
  w.push_back({{-4.0, -7.5}, {-4.0, 1.0}});  // partition, open above y = 1
  w.push_back({{3.0, 2.0}, {8.0, 2.0}});     // long wall, open at both ends
  alandr_test::addBox(w, 5.0, -5.0, 6.5, -3.5);
  alandr_test::addBox(w, -8.0, 3.0, -6.5, 5.5);
  alandr_test::addBox(w, -1.0, 3.0, 0.5, 4.0);
  w.push_back({{0.0, -4.0}, {2.0, -2.5}});
  return w;
}

/// Mapping poses on a 2.5 m grid, those at least 0.5 m from every wall.
std::vector<Pose2D> gridPoses(const std::vector<Segment>& world, double x0, double y0, double x1, double y1)
{
  std::vector<Pose2D> poses;
  for (double x = x0; x <= x1; x += 2.5)
  {
    for (double y = y0; y <= y1; y += 2.5)
    {
      if (clearance(world, Eigen::Vector2d(x, y)) >= 0.5)
      {
        poses.emplace_back(x, y, 0.0);
      }
    }
  }
  return poses;
}

std::unique_ptr<OccupancyGrid> floorMap()
{
  const std::vector<Segment> w = floorWorld();
  return mapWorld(w, MapLimits(RES, Eigen::Vector2d(-10.5, -8.0), 420, 320), gridPoses(w, -8.75, -6.25, 8.75, 6.25));
}

/// The matcher's cell values (0 .. 255) at the cells of 'over' (default: the matcher's own), read one cell at a time
/// through scoreAt with a single point at the cell's centre; 'outside' is the value of a point far off the grid.
struct CellValues
{
  MapLimits limits;
  std::vector<int> values;  // row-major, x fastest
  int outside = 0;
  int at(int x, int y) const
  {
    return limits.contains(Eigen::Vector2i(x, y)) ? values[static_cast<size_t>(y * limits.sizeX() + x)] : outside;
  }
};
CellValues cellValues(const CorrelativeMatcher& matcher, const MapLimits* over = nullptr)
{
  CellValues v;
  v.limits = over ? *over : matcher.limits();
  auto value_of = [&](const Eigen::Vector2d& p)
  { return static_cast<int>(std::lround(255.0 * matcher.scoreAt({p}, Pose2D()))); };
  for (int y = 0; y < v.limits.sizeY(); ++y)
  {
    for (int x = 0; x < v.limits.sizeX(); ++x)
    {
      v.values.push_back(value_of(v.limits.cellCenter(Eigen::Vector2i(x, y))));
    }
  }
  v.outside = value_of(v.limits.origin() - Eigen::Vector2d(100.0, 100.0));
  return v;
}

/// Brute force: the score of every pose of the lattice that match() documents, best kept. Per heading the points are
/// mapped to cells at offset (0, 0); offset (i, j) moves every point by (i, j) cells.
struct Exhaustive
{
  double best = -1.0;
  long size = 0;
};
Exhaustive bruteForce(const CorrelativeMatcherParams& p, const CellValues& values,
                      const std::vector<Eigen::Vector2d>& points, const Pose2D& seed, double step)
{
  const double r = values.limits.resolution();
  const int k_max = static_cast<int>(std::ceil(p.angular_window_rad / step - 1e-9));
  const int n = static_cast<int>(std::ceil(p.linear_window_m / r - 1e-9));
  Exhaustive e;
  std::vector<Eigen::Vector2i> cells(points.size());
  for (int k = -k_max; k <= k_max; ++k)
  {
    const Pose2D at_heading(seed.x, seed.y, alandr::normalizeAngle(seed.theta + k * step));
    for (size_t q = 0; q < points.size(); ++q)
    {
      cells[q] = values.limits.cellIndex(alandr::transformPoint(at_heading, points[q]));
    }
    for (int i = -n; i <= n; ++i)
    {
      for (int j = -n; j <= n; ++j)
      {
        long sum = 0;
        for (const Eigen::Vector2i& c : cells)
        {
          sum += values.at(c.x() + i, c.y() + j);
        }
        e.best = std::max(e.best, static_cast<double>(sum) / (255.0 * static_cast<double>(points.size())));
        ++e.size;
      }
    }
  }
  return e;
}

double cpuMs(std::clock_t since)
{
  return 1000.0 * static_cast<double>(std::clock() - since) / CLOCKS_PER_SEC;
}
}  // namespace

TEST(CorrelativeMatcher, FindsThePoseFromAnOffsetSeed)
{
  const auto grid = roomMap();
  const CorrelativeMatcher matcher(*grid, CorrelativeMatcherParams());
  const Pose2D truth(0.83, -1.37, 0.35);  // not one of the mapping poses
  const auto points = alandr_test::simulateScan(alandr_test::roomWorld(), truth);
  const Pose2D seed(truth.x + 0.6, truth.y - 0.4, truth.theta + alandr::deg2rad(20.0));
  const CorrelativeMatch m = matcher.match(points, seed);
  ASSERT_TRUE(m.found) << "score " << m.score;
  EXPECT_LE(std::abs(m.pose.x - truth.x), RES) << "x " << m.pose.x;
  EXPECT_LE(std::abs(m.pose.y - truth.y), RES) << "y " << m.pose.y;
  EXPECT_LE(std::abs(alandr::angleDiff(m.pose.theta, truth.theta)), m.angular_step_rad) << "theta " << m.pose.theta;
  EXPECT_GE(m.score, matcher.params().min_score);
  EXPECT_DOUBLE_EQ(matcher.scoreAt(points, m.pose), m.score) << "the reported score is the score of the pose";
  EXPECT_GT(m.angular_step_rad, 0.0);
  EXPECT_LT(m.angular_step_rad, alandr::deg2rad(1.0)) << "derived from ranges of several metres at 5 cm";
}

TEST(CorrelativeMatcher, APoseBeyondTheWindowIsFlaggedWhereItsBestLiesOnTheBorder)
{
  const auto grid = roomMap();
  CorrelativeMatcherParams params;
  params.linear_window_m = 0.3;
  params.min_score = 0.0;  // always found: the flag is what is tested
  const CorrelativeMatcher matcher(*grid, params);
  const Pose2D truth(0.83, -1.37, 0.35);
  const auto points = alandr_test::simulateScan(alandr_test::roomWorld(), truth);
  const CorrelativeMatch inside = matcher.match(points, Pose2D(truth.x + 0.2, truth.y - 0.1, truth.theta + 0.1));
  ASSERT_TRUE(inside.found);
  EXPECT_FALSE(inside.at_window_edge) << "the peak is inside the window: " << inside.pose.x << " " << inside.pose.y;
  EXPECT_LE(std::abs(inside.pose.x - truth.x), RES);
  // 0.6 m off in x: the window (+- 0.3 m) cannot reach the true pose, and the best it holds lies on its border,
  // towards the truth.
  const Pose2D seed(truth.x + 0.6, truth.y, truth.theta);
  const CorrelativeMatch beyond = matcher.match(points, seed);
  ASSERT_TRUE(beyond.found);
  EXPECT_TRUE(beyond.at_window_edge) << beyond.pose.x << " " << beyond.pose.y << " " << beyond.pose.theta;
  EXPECT_NEAR(beyond.pose.x, seed.x - params.linear_window_m, 1e-9);
  // The same for the heading: 40 deg off with a +- 20 deg window.
  params.linear_window_m = 0.1;
  params.angular_window_rad = alandr::deg2rad(20.0);
  const CorrelativeMatcher narrow(*grid, params);
  const CorrelativeMatch turned = narrow.match(points, Pose2D(truth.x, truth.y, truth.theta + alandr::deg2rad(40.0)));
  ASSERT_TRUE(turned.found);
  EXPECT_TRUE(turned.at_window_edge) << turned.pose.theta;
  // Windows given to match() instead of the params' (GraphSlam widens them with the travel): the same search as a
  // matcher built with those windows.
  params.linear_window_m = 0.3;
  const CorrelativeMatcher wide(*grid, params);
  const CorrelativeMatch by_params = wide.match(points, seed);
  const CorrelativeMatch by_call = narrow.match(points, seed, 0.3, params.angular_window_rad);
  EXPECT_TRUE(by_call.at_window_edge);
  EXPECT_EQ(by_call.pose.x, by_params.pose.x);
  EXPECT_EQ(by_call.pose.y, by_params.pose.y);
  EXPECT_EQ(by_call.pose.theta, by_params.pose.theta);
  EXPECT_EQ(by_call.score, by_params.score);
  EXPECT_EQ(by_call.lattice_size, by_params.lattice_size);
  EXPECT_THROW(narrow.match(points, seed, -1.0, 0.1), std::invalid_argument);
  EXPECT_THROW(narrow.match(points, seed, 1.0, 4.0), std::invalid_argument);
}

TEST(CorrelativeMatcher, CellValuesAreQuantisedProbabilitiesAndUnknownCellsCountLow)
{
  const auto grid = roomMap();
  const CorrelativeMatcher matcher(*grid, CorrelativeMatcherParams());
  const CellValues v = cellValues(matcher, &grid->limits());
  int known = 0, unknown = 0, wrong = 0;
  for (int y = 0; y < grid->limits().sizeY(); ++y)
  {
    for (int x = 0; x < grid->limits().sizeX(); ++x)
    {
      const bool is_known = grid->isKnown(x, y);
      (is_known ? known : unknown)++;
      const double expected = is_known ? grid->probability(x, y) : 0.1;
      if (std::abs(v.at(x, y) / 255.0 - expected) > 0.5 / 255.0 + 1e-9)
      {
        ++wrong;
      }
    }
  }
  EXPECT_EQ(wrong, 0) << "of " << known << " known and " << unknown << " unknown cells";
  EXPECT_GT(known, 10000);
  EXPECT_GT(unknown, 1000);
  EXPECT_EQ(v.outside, 26) << "outside the grid = unknown = round(0.1 * 255)";

  CorrelativeMatcherParams p;
  p.unknown_probability = 0.0;
  p.branch_and_bound_depth = 3;
  const CorrelativeMatcher zero(*grid, p);
  EXPECT_EQ(cellValues(zero).outside, 0);
  // Only the box of the known cells is kept: the same cells as the grid there.
  const Eigen::AlignedBox2i box = grid->knownCells();
  ASSERT_FALSE(box.isEmpty());
  const MapLimits& kept = zero.limits();
  EXPECT_EQ(kept.sizeX(), box.sizes().x() + 1);
  EXPECT_EQ(kept.sizeY(), box.sizes().y() + 1);
  EXPECT_LT(kept.sizeX() * kept.sizeY(), grid->limits().sizeX() * grid->limits().sizeY());
  EXPECT_NEAR((kept.origin() - grid->limits().mapToWorld(box.min().cast<double>())).norm(), 0.0, 1e-9);
  // One byte per cell and level, every level padded as the coarsest (depth 3: width 4, 3 cells) in x and y.
  const size_t sx = static_cast<size_t>(kept.sizeX()), sy = static_cast<size_t>(kept.sizeY());
  EXPECT_EQ(zero.memoryBytes(), 3 * (sx + 3) * (sy + 3));
}

TEST(CorrelativeMatcher, BestScoreEqualsExhaustiveLatticeSearchWithFarFewerCandidates)
{
  const auto grid = roomMap();
  CorrelativeMatcherParams any;
  any.min_score = 0.0;  // always returns the lattice's best, whatever it is
  const CorrelativeMatcher matcher(*grid, any);
  const CorrelativeMatcher thresholded(*grid, CorrelativeMatcherParams());
  const CellValues values = cellValues(matcher);
  const auto world = alandr_test::roomWorld();
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> ux(-4.5, 4.5), uy(-3.5, 3.5), uth(-M_PI, M_PI), off(-0.5, 0.5),
      off_th(-alandr::deg2rad(20.0), alandr::deg2rad(20.0));
  long scored = 0, lattice = 0;
  int found_thresholded = 0;
  for (int trial = 0; trial < 20; ++trial)
  {
    Pose2D truth;
    do
    {
      truth = Pose2D(ux(rng), uy(rng), uth(rng));
    } while (clearance(world, Eigen::Vector2d(truth.x, truth.y)) < 0.5);
    const Pose2D seed(truth.x + off(rng), truth.y + off(rng), truth.theta + off_th(rng));
    const auto points = alandr_test::simulateScan(world, truth);
    const CorrelativeMatch m = matcher.match(points, seed);
    const Exhaustive oracle = bruteForce(matcher.params(), values, points, seed, m.angular_step_rad);
    ASSERT_TRUE(m.found);
    EXPECT_EQ(m.score, oracle.best) << "trial " << trial;
    EXPECT_DOUBLE_EQ(matcher.scoreAt(points, m.pose), m.score) << "trial " << trial;
    EXPECT_EQ(m.lattice_size, oracle.size) << "trial " << trial;
    // Where many neighbours of the best pose have bounds above it (walls the scan can slide along), a single
    // search descends much further (up to a quarter of the lattice here); without pruning it would score about 4/3
    // of the lattice.
    EXPECT_LT(m.candidates_scored, oracle.size / 3) << "trial " << trial;
    // With the default min_score the same best when it reaches 0.55, else nothing.
    const CorrelativeMatch t = thresholded.match(points, seed);
    EXPECT_EQ(t.found, oracle.best >= thresholded.params().min_score) << "trial " << trial << " best " << oracle.best;
    if (t.found)
    {
      EXPECT_EQ(t.score, oracle.best) << "trial " << trial;
      ++found_thresholded;
    }
    scored += m.candidates_scored;
    lattice += oracle.size;
    std::cout << "trial " << trial << ": best " << m.score << ", scored " << m.candidates_scored << " of "
              << oracle.size << " lattice poses (" << 100.0 * m.candidates_scored / oracle.size << " %)"
              << (t.found ? "" : ", below min_score") << "\n";
  }
  std::cout << "20 trials: branch and bound scored " << scored << " candidates, exhaustive search " << lattice << " ("
            << 100.0 * scored / lattice << " %); " << found_thresholded << " reach min_score\n";
  EXPECT_LT(scored, lattice / 10) << "over the 20 trials";
  RecordProperty("bnb_candidates", std::to_string(scored));
  RecordProperty("lattice_candidates", std::to_string(lattice));
  EXPECT_GE(found_thresholded, 15) << "scans from inside the room mostly match the room";
}

TEST(CorrelativeMatcher, ScanOfAnotherRoomIsNotFound)
{
  const auto grid = roomMap();
  // An octagonal room of 3 m radius with a pillar: no corner of it fits the rectangular room.
  std::vector<Segment> other;
  for (int i = 0; i < 8; ++i)
  {
    const double a0 = M_PI / 8 + i * M_PI / 4, a1 = a0 + M_PI / 4;
    other.push_back({{3.0 * std::cos(a0), 3.0 * std::sin(a0)}, {3.0 * std::cos(a1), 3.0 * std::sin(a1)}});
  }
  alandr_test::addBox(other, 0.8, 0.6, 1.3, 1.1);
  const auto foreign = alandr_test::simulateScan(other, Pose2D(-0.5, -0.3, 0.2));
  const Pose2D seed(0.5, -1.5, 0.4);

  const CorrelativeMatcher matcher(*grid, CorrelativeMatcherParams());
  const CorrelativeMatch m = matcher.match(foreign, seed);
  EXPECT_FALSE(m.found) << "score " << m.score;
  EXPECT_EQ(m.score, 0.0);
  EXPECT_EQ(m.pose.x, seed.x);

  // Its best score on the lattice (min_score 0) is well below min_score; the room's own scan near the seed is found.
  CorrelativeMatcherParams any;
  any.min_score = 0.0;
  const CorrelativeMatcher unthresholded(*grid, any);
  const CorrelativeMatch best = unthresholded.match(foreign, seed);
  std::cout << "foreign scan: best lattice score " << best.score << " (min_score " << matcher.params().min_score
            << ")\n";
  EXPECT_LT(best.score, matcher.params().min_score);
  const auto own = alandr_test::simulateScan(alandr_test::roomWorld(), Pose2D(0.2, -1.2, 0.5));
  EXPECT_TRUE(matcher.match(own, seed).found);
}

TEST(CorrelativeMatcher, GlobalSearchFindsThePoseWithoutASeed)
{
  const auto grid = floorMap();
  const CorrelativeMatcher matcher(*grid, CorrelativeMatcherParams());
  const auto world = floorWorld();
  for (const Pose2D& truth : {Pose2D(7.3, -1.2, 2.0), Pose2D(-6.1, -4.4, -0.7), Pose2D(1.7, 4.9, 2.9)})
  {
    ASSERT_GE(clearance(world, Eigen::Vector2d(truth.x, truth.y)), 0.5);
    const auto points = alandr_test::simulateScan(world, truth);
    const CorrelativeMatch m = matcher.matchGlobal(points);
    ASSERT_TRUE(m.found) << "truth " << truth.x << " " << truth.y;
    EXPECT_LE(std::abs(m.pose.x - truth.x), RES) << "truth " << truth.x << " " << truth.y << ": x " << m.pose.x;
    EXPECT_LE(std::abs(m.pose.y - truth.y), RES) << "truth " << truth.x << " " << truth.y << ": y " << m.pose.y;
    EXPECT_LE(std::abs(alandr::angleDiff(m.pose.theta, truth.theta)), m.angular_step_rad)
        << "truth " << truth.x << " " << truth.y << ": theta " << m.pose.theta;
    std::cout << "global: score " << m.score << ", scored " << m.candidates_scored << " of " << m.lattice_size
              << " lattice poses\n";
  }
}

TEST(CorrelativeMatcher, BadParamsThrowNamingTheParameter)
{
  const OccupancyGrid grid(MapLimits(RES, Eigen::Vector2d(0.0, 0.0), 20, 20), OccupancyGridParams());
  EXPECT_NO_THROW(CorrelativeMatcherParams().validate());
  auto expect_bad = [&](const CorrelativeMatcherParams& p, const std::string& name)
  {
    try
    {
      const CorrelativeMatcher m(grid, p);
      ADD_FAILURE() << name << ": no exception";
    }
    catch (const std::invalid_argument& e)
    {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  CorrelativeMatcherParams p;
  p.linear_window_m = -0.5;
  expect_bad(p, "linear_window_m");
  p = CorrelativeMatcherParams();
  p.linear_window_m = std::nan("");
  expect_bad(p, "linear_window_m");
  p = CorrelativeMatcherParams();
  p.angular_window_rad = -0.1;
  expect_bad(p, "angular_window_rad");
  p = CorrelativeMatcherParams();
  p.angular_step_rad = -0.01;
  expect_bad(p, "angular_step_rad");
  p = CorrelativeMatcherParams();
  p.branch_and_bound_depth = 0;
  expect_bad(p, "branch_and_bound_depth");
  p.branch_and_bound_depth = 13;
  expect_bad(p, "branch_and_bound_depth");
  p = CorrelativeMatcherParams();
  p.min_score = -0.1;
  expect_bad(p, "min_score");
  p.min_score = 1.5;
  expect_bad(p, "min_score");
  p = CorrelativeMatcherParams();
  p.unknown_probability = 1.2;
  expect_bad(p, "unknown_probability");
}

TEST(CorrelativeMatcher, BenchmarkPrintsPrecomputationAndMatchTimes)
{
  // A 20 m x 20 m floor on a 400 x 400 map (a submap's size at 5 cm), the scanner's 360 beams.
  std::vector<Segment> world;
  alandr_test::addBox(world, -9.5, -9.5, 9.5, 9.5);
  world.push_back({{-3.0, -9.5}, {-3.0, 2.0}});
  world.push_back({{2.0, 4.0}, {9.5, 4.0}});
  alandr_test::addBox(world, 4.0, -6.0, 6.0, -4.5);
  alandr_test::addBox(world, -7.5, 5.0, -6.0, 7.0);
  world.push_back({{0.0, -5.0}, {2.5, -2.0}});
  const auto grid = mapWorld(world, MapLimits(RES, Eigen::Vector2d(-10.0, -10.0), 400, 400),
                             gridPoses(world, -8.75, -8.75, 8.75, 8.75));
  const Pose2D truth(6.2, 0.9, 2.4);
  const auto points = alandr_test::simulateScan(world, truth);

  CorrelativeMatcherParams params;
  std::clock_t t0 = std::clock();
  const CorrelativeMatcher matcher(*grid, params);
  const double precompute_ms = cpuMs(t0);

  const Pose2D seed(truth.x + 0.6, truth.y - 0.4, truth.theta + alandr::deg2rad(20.0));
  const int runs = 5;
  CorrelativeMatch local;
  t0 = std::clock();
  for (int i = 0; i < runs; ++i)
  {
    local = matcher.match(points, seed);
  }
  const double local_ms = cpuMs(t0) / runs;

  t0 = std::clock();
  const CorrelativeMatch global = matcher.matchGlobal(points);
  const double global_ms = cpuMs(t0);

  std::cout << "400 x 400 map, depth " << params.branch_and_bound_depth << ", " << points.size()
            << " points: precomputation " << precompute_ms << " ms CPU, " << matcher.memoryBytes() << " bytes\n"
            << "match 1 m / 30 deg: " << local_ms << " ms CPU, scored " << local.candidates_scored << " of "
            << local.lattice_size << " (step " << local.angular_step_rad << " rad)\n"
            << "matchGlobal: " << global_ms << " ms CPU, scored " << global.candidates_scored << " of "
            << global.lattice_size << " (step " << global.angular_step_rad << " rad)\n";
  RecordProperty("precompute_ms", std::to_string(precompute_ms));
  RecordProperty("match_ms", std::to_string(local_ms));
  RecordProperty("match_global_ms", std::to_string(global_ms));
  RecordProperty("memory_bytes", std::to_string(matcher.memoryBytes()));
  ASSERT_TRUE(local.found);
  ASSERT_TRUE(global.found);
  EXPECT_LE((Eigen::Vector2d(local.pose.x, local.pose.y) - Eigen::Vector2d(truth.x, truth.y)).norm(), 2 * RES);
  EXPECT_LE((Eigen::Vector2d(global.pose.x, global.pose.y) - Eigen::Vector2d(truth.x, truth.y)).norm(), 2 * RES);
}
