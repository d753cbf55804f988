// SPDX-License-Identifier: BSD-3-Clause
// Grid geometry (cell centres, borders, out of range), log-odds update counts, once-per-scan rule, the ray walk
// against a textbook Bresenham, the matching cache, growth.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <set>
#include <utility>

#include "alandr/grid/occupancy_grid.h"
#include "alandr/slam/multi_res_map.h"
#include "alandr/slam/scan_matcher.h"
#include "test_worlds.h"

using alandr::grid::MapLimits;
using alandr::grid::OccupancyGrid;
using alandr::grid::OccupancyGridParams;

TEST(MapLimits, WorldToCellAtCentresAndBorders)
{
  const MapLimits lim(0.5, Eigen::Vector2d(-1.0, 2.0), 4, 3);
  EXPECT_EQ(lim.cellIndex(Eigen::Vector2d(-1.0, 2.0)), Eigen::Vector2i(0, 0)) << "lower-left corner is in cell 0";
  EXPECT_EQ(lim.cellIndex(Eigen::Vector2d(-1.0 + 0.4999, 2.0 + 0.4999)), Eigen::Vector2i(0, 0));
  EXPECT_EQ(lim.cellIndex(Eigen::Vector2d(-0.5, 2.5)), Eigen::Vector2i(1, 1)) << "a border belongs to the upper cell";
  EXPECT_TRUE(lim.cellCenter(Eigen::Vector2i(0, 0)).isApprox(Eigen::Vector2d(-0.75, 2.25)));
  EXPECT_TRUE(lim.cellCenter(Eigen::Vector2i(3, 2)).isApprox(Eigen::Vector2d(0.75, 3.25)));
  EXPECT_EQ(lim.cellIndex(lim.cellCenter(Eigen::Vector2i(2, 1))), Eigen::Vector2i(2, 1));
  EXPECT_TRUE(lim.contains(Eigen::Vector2i(3, 2)));
  EXPECT_FALSE(lim.contains(Eigen::Vector2i(4, 2)));
  EXPECT_FALSE(lim.contains(lim.cellIndex(Eigen::Vector2d(-1.0001, 2.1))));
  EXPECT_FALSE(lim.contains(lim.cellIndex(Eigen::Vector2d(1.0, 2.1)))) << "max border is outside";
  EXPECT_TRUE(lim.worldToMap(lim.mapToWorld(Eigen::Vector2d(1.25, 0.75))).isApprox(Eigen::Vector2d(1.25, 0.75)));
  EXPECT_THROW(MapLimits(0.0, Eigen::Vector2d(0, 0), 4, 4), std::invalid_argument);
  EXPECT_THROW(MapLimits(0.1, Eigen::Vector2d(0, 0), 0, 4), std::invalid_argument);
}

TEST(OccupancyGrid, LogOddsUpdateCountsUseHectorFactors)
{
  OccupancyGrid g(MapLimits(0.1, Eigen::Vector2d(0, 0), 10, 10), OccupancyGridParams());
  const double l_free = std::log(0.4 / 0.6), l_occ = std::log(0.9 / 0.1);
  EXPECT_FALSE(g.isKnown(3, 3));
  EXPECT_FLOAT_EQ(g.probability(3, 3), 0.5f);
  for (int k = 1; k <= 3; ++k)
  {
    g.beginScan();
    g.updateOccupied(g.index(3, 3));
    g.updateFree(g.index(4, 4));
    EXPECT_NEAR(g.logOdds(3, 3), k * l_occ, 1e-5) << "after " << k << " hits";
    EXPECT_NEAR(g.logOdds(4, 4), k * l_free, 1e-5) << "after " << k << " misses";
  }
  EXPECT_GT(g.probability(3, 3), 0.99f);
  EXPECT_LT(g.probability(4, 4), 0.3f);
  // Once per scan: a second free update in the same scan does nothing; an end cell overrides a free crossing.
  g.beginScan();
  g.updateFree(g.index(5, 5));
  g.updateFree(g.index(5, 5));
  EXPECT_NEAR(g.logOdds(5, 5), l_free, 1e-5);
  g.updateOccupied(g.index(5, 5));
  EXPECT_NEAR(g.logOdds(5, 5), l_occ, 1e-5) << "end cell replaces the free update of the same scan";
  g.updateFree(g.index(5, 5));
  EXPECT_NEAR(g.logOdds(5, 5), l_occ, 1e-5) << "no free update after the end cell in the same scan";
}

TEST(OccupancyGrid, ClampBoundsLogOdds)
{
  OccupancyGridParams p;
  p.logodds_clamp = 3.0;
  OccupancyGrid g(MapLimits(0.1, Eigen::Vector2d(0, 0), 4, 4), p);
  for (int k = 0; k < 10; ++k)
  {
    g.beginScan();
    g.updateOccupied(g.index(1, 1));
  }
  EXPECT_NEAR(g.logOdds(1, 1), 3.0, 1e-6);
}

TEST(OccupancyGrid, RayMarksCrossedCellsFreeAndEndCellOccupied)
{
  OccupancyGrid g(MapLimits(0.1, Eigen::Vector2d(0, 0), 20, 5), OccupancyGridParams());
  EXPECT_TRUE(g.knownCells().isEmpty());
  g.beginScan();
  g.integrateRay(Eigen::Vector2d(0.5, 2.5), Eigen::Vector2d(10.5, 2.5), true);
  EXPECT_EQ(g.knownCells().min(), Eigen::Vector2i(0, 2));
  EXPECT_EQ(g.knownCells().max(), Eigen::Vector2i(10, 2));
  for (int x = 0; x < 10; ++x)
  {
    EXPECT_LT(g.logOdds(x, 2), 0.0f) << "cell " << x;
  }
  EXPECT_GT(g.logOdds(10, 2), 0.0f);
  EXPECT_FALSE(g.isKnown(11, 2));
  EXPECT_FALSE(g.isKnown(5, 3));
  // A ray leaving the grid is clipped without crashing.
  g.beginScan();
  g.integrateRay(Eigen::Vector2d(15.5, 2.5), Eigen::Vector2d(40.5, 2.5), true);
  EXPECT_LT(g.logOdds(19, 2), 0.0f);
  EXPECT_EQ(g.knownCells().max(), Eigen::Vector2i(19, 2));
}

TEST(OccupancyGrid, AFreeMarginLeavesTheCellsJustShortOfAHitUntouched)
{
  OccupancyGridParams p;
  p.free_margin_m = 0.25;  // 2.5 cells of 0.1 m
  OccupancyGrid g(MapLimits(0.1, Eigen::Vector2d(0, 0), 20, 5), p);
  g.beginScan();
  g.integrateRay(Eigen::Vector2d(0.5, 2.5), Eigen::Vector2d(10.5, 2.5), true);  // free walk up to x = 8.0
  for (int x = 0; x < 8; ++x)
  {
    EXPECT_LT(g.logOdds(x, 2), 0.0f) << "cell " << x;
  }
  EXPECT_FALSE(g.isKnown(8, 2));
  EXPECT_FALSE(g.isKnown(9, 2));
  EXPECT_GT(g.logOdds(10, 2), 0.0f);
  // A max-range ray (no hit) is free to its end; a hit closer than the margin marks only its end cell.
  g.beginScan();
  g.integrateRay(Eigen::Vector2d(0.5, 0.5), Eigen::Vector2d(10.5, 0.5), false);
  EXPECT_LT(g.logOdds(9, 0), 0.0f);
  g.beginScan();
  g.integrateRay(Eigen::Vector2d(0.5, 4.5), Eigen::Vector2d(2.5, 4.5), true);
  EXPECT_FALSE(g.isKnown(0, 4));
  EXPECT_FALSE(g.isKnown(1, 4));
  EXPECT_GT(g.logOdds(2, 4), 0.0f);
  p.free_margin_m = -0.1;
  EXPECT_THROW(OccupancyGrid(MapLimits(0.1, Eigen::Vector2d(0, 0), 4, 4), p), std::invalid_argument);
}

// Textbook all-octant Bresenham: the cells from (x0, y0) up to, excluding, (x1, y1).
std::set<std::pair<int, int>> bresenhamCells(int x0, int y0, int x1, int y1)
{
  std::set<std::pair<int, int>> out;
  const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0), sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  while (!(x0 == x1 && y0 == y1))
  {
    out.insert({x0, y0});
    const int e2 = 2 * err;
    if (e2 >= dy)
    {
      err += dy;
      x0 += sx;
    }
    if (e2 <= dx)
    {
      err += dx;
      y0 += sy;
    }
  }
  return out;
}

TEST(OccupancyGrid, RayWalkVisitsTheBresenhamCellsInEveryOctant)
{
  // Rays from inside the grid to end points all around it, inside (the fast linear-index walk) and outside (the
  // clipped walk), with and without the smoothed matching field: exactly the Bresenham cells inside the grid are
  // freed once, the end cell is occupied when inside, and nothing else is touched.
  const int n = 24;
  for (bool smooth : {false, true})
  {
    OccupancyGridParams p;
    p.smooth_match_field = smooth;
    for (int ex = -10; ex <= n + 9; ex += 3)
    {
      for (int ey = -10; ey <= n + 9; ey += 3)
      {
        OccupancyGrid g(MapLimits(0.1, Eigen::Vector2d(0, 0), n, n), p);
        g.beginScan();
        g.integrateRay(Eigen::Vector2d(11.3, 12.7), Eigen::Vector2d(ex + 0.6, ey + 0.2), true);
        const auto free_cells = bresenhamCells(11, 12, ex, ey);
        for (int y = 0; y < n; ++y)
        {
          for (int x = 0; x < n; ++x)
          {
            const bool end = x == ex && y == ey;
            const float expect = end ? g.logOddsOccupied() : free_cells.count({x, y}) ? g.logOddsFree() : 0.0f;
            ASSERT_FLOAT_EQ(g.logOdds(x, y), expect)
                << "ray to (" << ex << ", " << ey << "), cell (" << x << ", " << y << "), smooth " << smooth;
          }
        }
      }
    }
  }
}

TEST(OccupancyGrid, MatchValueFollowsTheProbabilityThroughFreeUpdates)
{
  // Hector's matching field (not smoothed) is the cell probability: it must stay equal to it when free updates
  // drive a cell down from occupied (positive log-odds), through zero, to the clamp.
  OccupancyGridParams p;
  p.logodds_clamp = 3.0;
  OccupancyGrid g(MapLimits(0.1, Eigen::Vector2d(0, 0), 12, 3), p);
  for (int k = 0; k < 3; ++k)
  {
    g.beginScan();
    g.integrateRay(Eigen::Vector2d(0.5, 1.5), Eigen::Vector2d(10.5, 1.5), true);
  }
  for (int k = 0; k < 20; ++k)
  {
    g.beginScan();
    g.integrateRay(Eigen::Vector2d(0.5, 1.5), Eigen::Vector2d(11.5, 1.5), true);
    EXPECT_FLOAT_EQ(g.matchValue(10, 1), g.probability(10, 1)) << "after " << k + 1 << " free crossings";
    EXPECT_FLOAT_EQ(g.matchValue(3, 1), g.probability(3, 1));
  }
  EXPECT_FLOAT_EQ(g.logOdds(10, 1), -3.0f) << "driven to the clamp";
}

TEST(OccupancyGrid, GrowKeepsContentsInPlace)
{
  OccupancyGrid g(MapLimits(0.1, Eigen::Vector2d(0, 0), 10, 10), OccupancyGridParams());
  g.beginScan();
  g.updateOccupied(g.index(2, 3));
  const Eigen::Vector2d p = g.limits().cellCenter(Eigen::Vector2i(2, 3));
  g.grow(4, 2, 1, 3);
  EXPECT_EQ(g.limits().sizeX(), 15);
  EXPECT_EQ(g.limits().sizeY(), 15);
  const Eigen::Vector2i c = g.limits().cellIndex(p);
  EXPECT_EQ(c, Eigen::Vector2i(6, 5));
  EXPECT_GT(g.logOdds(c.x(), c.y()), 0.0f);
  EXPECT_NEAR(g.limits().origin().x(), -0.4, 1e-12);
  EXPECT_NEAR(g.limits().origin().y(), -0.2, 1e-12);
}

TEST(OccupancyGrid, GrowKeepsEveryCellAndAddsUnknownOnes)
{
  auto make = []
  {
    auto g = std::make_unique<OccupancyGrid>(MapLimits(0.1, Eigen::Vector2d(0, 0), 9, 7), OccupancyGridParams());
    g->beginScan();
    g->integrateRay(Eigen::Vector2d(0.05, 0.05), Eigen::Vector2d(0.85, 0.65), true);
    g->integrateRay(Eigen::Vector2d(0.85, 0.05), Eigen::Vector2d(0.05, 0.55), true);
    return g;
  };
  const auto before = make();
  const auto grown = make();
  OccupancyGrid& g = *grown;
  g.grow(3, 1, 2, 4);
  ASSERT_EQ(g.limits().sizeX(), 14);
  ASSERT_EQ(g.limits().sizeY(), 12);
  for (int y = 0; y < 12; ++y)
  {
    for (int x = 0; x < 14; ++x)
    {
      const int ox = x - 3, oy = y - 1;
      if (ox >= 0 && ox < 9 && oy >= 0 && oy < 7)
      {
        EXPECT_EQ(g.logOdds(x, y), before->logOdds(ox, oy)) << x << ", " << y;
        EXPECT_EQ(g.matchValue(x, y), before->matchValue(ox, oy)) << x << ", " << y;
      }
      else
      {
        EXPECT_FALSE(g.isKnown(x, y)) << x << ", " << y;
        EXPECT_EQ(g.matchValue(x, y), 0.5f) << x << ", " << y;
      }
    }
  }
}

TEST(OccupancyGrid, CropKeepsTheBoxInPlaceAndNothingElse)
{
  // A 20 x 16 grid with two rays, in a smoothed field (field_sum_ too): cropped to a box that sticks out of the grid
  // on the left, every kept cell has its value at the same world point; an empty box keeps one cell.
  OccupancyGridParams params;
  params.smooth_match_field = true;
  auto make = [&params]
  {
    auto g = std::make_unique<OccupancyGrid>(MapLimits(0.1, Eigen::Vector2d(-1.0, 0.5), 20, 16), params);
    g->beginScan();
    g->integrateRay(Eigen::Vector2d(2.5, 3.5), Eigen::Vector2d(14.5, 9.5), true);
    g->integrateRay(Eigen::Vector2d(12.5, 2.5), Eigen::Vector2d(4.5, 12.5), true);
    return g;
  };
  const auto before = make();
  const auto cropped = make();
  OccupancyGrid& g = *cropped;
  g.crop(Eigen::AlignedBox2i(Eigen::Vector2i(-3, 2), Eigen::Vector2i(15, 13)));
  ASSERT_EQ(g.limits().sizeX(), 16);
  ASSERT_EQ(g.limits().sizeY(), 12);
  EXPECT_NEAR(g.limits().origin().x(), -1.0, 1e-12);
  EXPECT_NEAR(g.limits().origin().y(), 0.7, 1e-12);
  int known = 0;
  for (int y = 0; y < 12; ++y)
  {
    for (int x = 0; x < 16; ++x)
    {
      const Eigen::Vector2i o = before->limits().cellIndex(g.limits().cellCenter(Eigen::Vector2i(x, y)));
      ASSERT_EQ(o, Eigen::Vector2i(x, y + 2));
      EXPECT_EQ(g.logOdds(x, y), before->logOdds(o.x(), o.y())) << x << ", " << y;
      EXPECT_EQ(g.matchValue(x, y), before->matchValue(o.x(), o.y())) << x << ", " << y;
      known += g.isKnown(x, y) ? 1 : 0;
    }
  }
  EXPECT_GT(known, 20);
  EXPECT_EQ(g.matchValue(16, 0), g.unknownMatchValue()) << "outside: unknown";
  g.crop(Eigen::AlignedBox2i());
  EXPECT_EQ(g.limits().sizeX(), 1);
  EXPECT_EQ(g.limits().sizeY(), 1);
}

TEST(OccupancyGrid, KnownCellsIsTheBoxOfEveryKnownCell)
{
  // Random sets of known cells, against a scan of every cell: single cells, cells inside rows already spanned, rows
  // that widen the box on one side only.
  std::mt19937 rng(7);
  auto below = [&rng](int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng); };
  for (int trial = 0; trial < 300; ++trial)
  {
    const int sx = 1 + below(40), sy = 1 + below(30);
    OccupancyGrid g(MapLimits(0.1, Eigen::Vector2d(0, 0), sx, sy), OccupancyGridParams());
    g.beginScan();
    const int n = below(12);
    for (int k = 0; k < n; ++k)
    {
      g.updateOccupied(g.index(below(sx), below(sy)));
    }
    Eigen::AlignedBox2i expected;
    for (int y = 0; y < sy; ++y)
    {
      for (int x = 0; x < sx; ++x)
      {
        if (g.isKnown(x, y))
        {
          expected.extend(Eigen::Vector2i(x, y));
        }
      }
    }
    const Eigen::AlignedBox2i box = g.knownCells();
    ASSERT_EQ(box.isEmpty(), expected.isEmpty()) << "trial " << trial;
    if (!expected.isEmpty())
    {
      EXPECT_EQ(box.min(), expected.min()) << "trial " << trial;
      EXPECT_EQ(box.max(), expected.max()) << "trial " << trial;
    }
  }
}

TEST(MultiResMap, LevelsHalveResolutionAndGrowTogether)
{
  alandr::slam::MultiResMap m(MapLimits(0.05, Eigen::Vector2d(-1, -1), 40, 40), 3, OccupancyGridParams());
  ASSERT_EQ(m.levels(), 3);
  EXPECT_NEAR(m.level(1).limits().resolution(), 0.1, 1e-12);
  EXPECT_NEAR(m.level(2).limits().resolution(), 0.2, 1e-12);
  EXPECT_EQ(m.level(2).limits().sizeX(), 10);
  // End points 3 m away: the map must grow (with margin) and keep its levels aligned.
  const std::vector<Eigen::Vector2d> pts = {Eigen::Vector2d(3.0, 0.0), Eigen::Vector2d(0.0, -2.5)};
  const auto ev = m.integrate(pts, alandr::Pose2D(), alandr::Pose2D(), true, 0.5);
  EXPECT_TRUE(ev.grown);
  EXPECT_EQ(ev.points_outside, 0);
  for (int l = 0; l < 3; ++l)
  {
    const auto& lim = m.level(l).limits();
    EXPECT_TRUE(lim.origin().isApprox(m.finest().limits().origin())) << "level " << l;
    EXPECT_NEAR(lim.sizeX() * lim.resolution(), m.finest().limits().sizeX() * 0.05, 1e-9) << "level " << l;
    EXPECT_GT(
        m.level(l).logOdds(lim.cellIndex(Eigen::Vector2d(3.0, 0.0)).x(), lim.cellIndex(Eigen::Vector2d(3.0, 0.0)).y()),
        0.0f);
  }
  // Without growth: reported, not silent.
  alandr::slam::MultiResMap fixed(MapLimits(0.05, Eigen::Vector2d(-1, -1), 40, 40), 2, OccupancyGridParams());
  const auto ev2 = fixed.integrate(pts, alandr::Pose2D(), alandr::Pose2D(), false, 0.5);
  EXPECT_FALSE(ev2.grown);
  EXPECT_TRUE(ev2.near_edge);
  EXPECT_EQ(ev2.points_outside, 2);
}

TEST(MultiResMap, KeepFinestOnlyCropsToTheKnownCellsAndMatchesAsBefore)
{
  // Two maps of the same three room scans, one of them finished (keepFinestOnly): one level left, cropped to 3 cells
  // around its known cells, every cell's value at the same world point, and the finest-level matches of scans from
  // near and far poses the same (as the loop-closure refinement uses them; to 1e-9: the cell coordinates are taken
  // from another origin, so the last bits differ), with the raw probabilities and with a smoothed field.
  for (const bool smooth : {false, true})
  {
    OccupancyGridParams gp;
    auto make = [&]
    {
      auto m = std::make_unique<alandr::slam::MultiResMap>(MapLimits(0.05, Eigen::Vector2d(-8.0, -8.0), 320, 320), 3,
                                                           gp, smooth ? 0 : 3);
      for (const alandr::Pose2D& at :
           {alandr::Pose2D(-2.0, -1.0, 0.3), alandr::Pose2D(-1.0, -0.5, 1.0), alandr::Pose2D(0.5, 0.0, 2.0)})
      {
        m->integrate(alandr_test::simulateScan(alandr_test::roomWorld(), at), at, at, true, 1.0);
      }
      return m;
    };
    const auto whole = make();
    const auto finished = make();
    finished->keepFinestOnly();
    ASSERT_EQ(finished->levels(), 1);
    const OccupancyGrid& a = whole->finest();
    const OccupancyGrid& b = finished->finest();
    const Eigen::AlignedBox2i known = b.knownCells();
    EXPECT_EQ(known.min(), Eigen::Vector2i(3, 3));
    EXPECT_EQ(known.max(), Eigen::Vector2i(b.limits().sizeX() - 4, b.limits().sizeY() - 4));
    EXPECT_LT(b.limits().sizeX() * b.limits().sizeY(), a.limits().sizeX() * a.limits().sizeY() / 2);
    for (int y = 0; y < b.limits().sizeY(); ++y)
    {
      for (int x = 0; x < b.limits().sizeX(); ++x)
      {
        const Eigen::Vector2i i = a.limits().cellIndex(b.limits().cellCenter(Eigen::Vector2i(x, y)));
        ASSERT_EQ(b.logOdds(x, y), a.logOdds(i.x(), i.y()));
        ASSERT_EQ(b.matchValue(x, y), a.matchValue(i.x(), i.y()));
      }
    }
    alandr::slam::ScanMatcher matcher{alandr::slam::ScanMatcherParams()};
    for (const alandr::Pose2D& truth : {alandr::Pose2D(-1.5, -0.8, 0.6), alandr::Pose2D(3.5, 2.5, -2.0)})
    {
      const std::vector<Eigen::Vector2d> scan = alandr_test::simulateScan(alandr_test::roomWorld(), truth);
      const alandr::Pose2D seed(truth.x + 0.1, truth.y - 0.08, truth.theta + 0.05);
      const alandr::slam::MatchResult ma = matcher.match(a, scan, seed, 10, seed);
      const alandr::slam::MatchResult mb = matcher.match(b, scan, seed, 10, seed);
      const char* what = smooth ? "smoothed" : "raw";
      EXPECT_NEAR(mb.pose.x, ma.pose.x, 1e-9) << what;
      EXPECT_NEAR(mb.pose.y, ma.pose.y, 1e-9) << what;
      EXPECT_NEAR(mb.pose.theta, ma.pose.theta, 1e-9) << what;
      EXPECT_NEAR(mb.score, ma.score, 1e-9) << what;
      EXPECT_TRUE(mb.covariance.isApprox(ma.covariance, 1e-6)) << what;
    }
  }
}
