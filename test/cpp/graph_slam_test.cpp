// SPDX-License-Identifier: BSD-3-Clause
// GraphSlam: a lap of a ring corridor with a wheel slip where the lidar cannot see it, so the front end alone comes
// back 1.6 m off the start; loop closure brings it back, inside update() and in the background, with a slip beyond
// the base search window too (the window grows with the travel since the last closure), and a false closure offered
// on purpose is switched off, and each finished submap moves with its middle scan. Also: no submaps = the front end
// alone (same poses, no graph work), the composed map (kept summed between calls: the same as composed at once), a
// reset on a time jump, and the same lap and map with the map updates in a thread of their own.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <vector>

#include "alandr/slam/graph_slam.h"
#include "test_worlds.h"

using alandr::Pose2D;
using alandr::slam::GraphSlam;
using alandr::slam::ScanInput;
using alandr::slam::SlamParams;

namespace
{
/// A 2 m wide ring corridor around an 18 m x 10 m block, with a different obstacle near each corner.
std::vector<alandr_test::Segment> ringWorld()
{
  std::vector<alandr_test::Segment> w;
  alandr_test::addBox(w, -10, -6, 10, 6);
  alandr_test::addBox(w, -8, -4, 8, 4);
  alandr_test::addBox(w, -9.8, -5.8, -9.3, -5.5);  // south-west
  alandr_test::addBox(w, 9.2, -5.9, 9.9, -5.0);    // south-east
  w.push_back({{9.0, 5.9}, {9.9, 5.2}});           // north-east
  alandr_test::addBox(w, -9.9, 4.6, -9.6, 5.9);    // north-west
  return w;
}

struct Drive
{
  std::vector<Pose2D> truth;
  std::vector<Pose2D> odom;
};

/// Around the ring counter-clockwise from the south-west corner, 0.1 m per scan on the straights and 10 deg turns in
/// place at the corners, then 'extra_m' past the start. The odometry reports 3 % more translation than driven, and
/// in the middle of the north straight, where the lidar sees only the two side walls, a 'slip_m' step that was not
/// driven (a wheel slip reported as motion): the front end cannot see it and is off by that much for the rest of
/// the lap.
Drive lap(double extra_m, double slip_m = 1.5)
{
  Drive d;
  const std::vector<Eigen::Vector2d> corners = {{-9, -5}, {9, -5}, {9, 5}, {-9, 5}, {-9, -5}};
  Pose2D truth(-9, -5, 0.0), odom;
  auto add = [&](const Pose2D& step_true)
  {
    truth = compose(truth, step_true);
    const bool slip = d.truth.size() == 400;
    odom = compose(odom, Pose2D(step_true.x * 1.03 + (slip ? slip_m : 0.0), step_true.y, step_true.theta));
    d.truth.push_back(truth);
    d.odom.push_back(odom);
  };
  d.truth.push_back(truth);
  d.odom.push_back(odom);
  for (size_t c = 1; c < corners.size(); ++c)
  {
    const double len = (corners[c] - corners[c - 1]).norm() + (c + 1 == corners.size() ? extra_m : 0.0);
    for (int k = 0; k < static_cast<int>(std::round(len / 0.1)); ++k)
    {
      add(Pose2D(0.1, 0.0, 0.0));
    }
    if (c + 1 < corners.size())
    {
      for (int k = 0; k < 9; ++k)
      {
        add(Pose2D(0.0, 0.0, alandr::deg2rad(10.0)));
      }
    }
  }
  return d;
}

SlamParams ringParams()
{
  SlamParams p;  // the CARMEN defaults, with the dense-scan matching of config/slam.yaml
  p.map_size = 512;
  p.submap_scans = 20;
  p.submap_size = 160;
  p.match_rotation_search = 0.0;
  p.map_update_distance_thresh = 0.2;
  p.map_update_angle_thresh = 0.3;
  p.prior_weight_trans = 3000.0;  // where the lidar cannot say how far the robot went, the odometry does
  p.initial_pose = Pose2D(-9, -5, 0.0);
  return p;
}

/// Scan i of the drive at 'stamp': 6 m of range, so that in the middle of a straight only the two side walls are seen.
ScanInput ringScan(const Drive& d, size_t i, double stamp)
{
  ScanInput in;
  in.stamp = stamp;
  in.points_base = alandr_test::simulateScan(ringWorld(), d.truth[i], 360, 2 * M_PI * 359.0 / 360.0, 6.0);
  in.has_odom = true;
  in.odom_pose = d.odom[i];
  return in;
}

struct LapResult
{
  std::vector<Pose2D> online;
  std::vector<Pose2D> final_poses;
  alandr::slam::GraphSlamStats stats;
};

LapResult run(const SlamParams& p, const Drive& d, bool background = false)
{
  GraphSlam slam(p, background);
  LapResult r;
  for (size_t i = 0; i < d.truth.size(); ++i)
  {
    r.online.push_back(slam.update(ringScan(d, i, 0.1 * static_cast<double>(i))).pose);
  }
  slam.finish();
  r.final_poses = slam.trajectory();
  r.stats = slam.stats();
  return r;
}

double rmse(const std::vector<Pose2D>& est, const std::vector<Pose2D>& truth)
{
  double sq = 0.0;
  for (size_t i = 0; i < est.size(); ++i)
  {
    sq += std::pow(est[i].x - truth[i].x, 2) + std::pow(est[i].y - truth[i].y, 2);
  }
  return std::sqrt(sq / static_cast<double>(est.size()));
}
}  // namespace

TEST(GraphSlam, ALapOfARingCorridorIsClosed)
{
  const Drive d = lap(4.0);
  SlamParams open = ringParams();
  open.loop_closure = false;
  const LapResult without = run(open, d);
  const LapResult with = run(ringParams(), d);
  const double end_without =
      std::hypot(without.final_poses.back().x - d.truth.back().x, without.final_poses.back().y - d.truth.back().y);
  const double end_with =
      std::hypot(with.final_poses.back().x - d.truth.back().x, with.final_poses.back().y - d.truth.back().y);
  std::cout << "ring lap: front end alone RMSE " << rmse(without.final_poses, d.truth) << " m, end " << end_without
            << " m; with loop closure RMSE " << rmse(with.final_poses, d.truth) << " m, end " << end_with << " m, "
            << with.stats.loop_closures << " closures of " << with.stats.loop_searches << " searches, "
            << with.stats.optimisations << " optimisations, " << with.stats.backend_cpu_ms_total << " ms back end"
            << std::endl;
  ASSERT_GT(end_without, 1.0) << "the slip must put the front end off for the test to mean anything";
  EXPECT_EQ(without.stats.loop_closures, 0);
  EXPECT_EQ(without.stats.loop_candidates_scored, 0);
  EXPECT_GT(with.stats.loop_closures, 0);
  EXPECT_GT(with.stats.optimisations, 0);
  // Every search scores at least its window's coarsest blocks, one per heading at least.
  EXPECT_GT(with.stats.loop_candidates_scored, 100L * with.stats.loop_searches);
  EXPECT_LT(end_with, 0.15);
  // The graph spreads the correction over the lap (it cannot tell where the slip was), so the lap as a whole is
  // no worse than the front end's.
  EXPECT_LE(rmse(with.final_poses, d.truth), rmse(without.final_poses, d.truth));
  // The pose given out after the closure is corrected too, not only the final trajectory.
  EXPECT_LT(std::hypot(with.online.back().x - d.truth.back().x, with.online.back().y - d.truth.back().y), 0.15);
}

TEST(GraphSlam, ASubmapMovesWithItsMiddleScan)
{
  // What a submap holds is drawn by all of its scans, where the front end put them. Here the scans after the slip
  // are 1.5 m off along the north straight, and the closures move them back, so the graph bends the scans of a
  // submap apart. A submap is tied to its first scan until its middle one (scan submap_scans, counting from 0) comes,
  // then to that one: after the lap each finished submap sits where its middle scan says; the first submap stays with
  // its first.
  const Drive d = lap(4.0);
  const SlamParams p = ringParams();
  GraphSlam slam(p);
  std::vector<Pose2D> local;                 // the front end's pose of every scan (SLAM frame)
  std::vector<std::vector<size_t>> members;  // per submap id, the scans inserted into it
  std::vector<Pose2D> origins;               // per submap id, its origin (SLAM frame)
  for (size_t i = 0; i < d.truth.size(); ++i)
  {
    const alandr::slam::GraphSlamUpdate u = slam.update(ringScan(d, i, 0.1 * static_cast<double>(i)));
    local.push_back(u.front_end.pose);
    for (const auto& s : slam.frontEnd().activeSubmaps())
    {
      origins.resize(std::max(origins.size(), static_cast<size_t>(s->id) + 1));
      origins[static_cast<size_t>(s->id)] = s->origin;
    }
    for (int id : u.front_end.inserted_into)
    {
      members.resize(std::max(members.size(), static_cast<size_t>(id) + 1));
      members[static_cast<size_t>(id)].push_back(i);
    }
  }
  slam.finish();
  ASSERT_GT(slam.stats().loop_closures, 0);
  EXPECT_THROW(slam.submapPose(static_cast<int>(origins.size())), std::out_of_range);
  const std::vector<Pose2D> poses = slam.trajectory();
  // How far submap id's optimised origin is from where scan i's optimised pose puts it (the front end's relation).
  auto off = [&](int id, size_t i)
  {
    const Pose2D said = compose(poses[i], between(local[i], origins[static_cast<size_t>(id)]));
    return translationNorm(between(said, slam.submapPose(id)));
  };
  const int finished = slam.frontEnd().activeSubmaps().front()->id;
  ASSERT_GE(finished, 10);
  const size_t middle = static_cast<size_t>(p.submap_scans);
  EXPECT_LT(off(0, members[0].front()), 0.01);
  double bent = 0.0;  // the largest difference between what a finished submap's first and middle scans say
  for (int id = 1; id < finished; ++id)
  {
    const std::vector<size_t>& m = members[static_cast<size_t>(id)];
    ASSERT_EQ(m.size(), 2 * middle) << "submap " << id;
    EXPECT_LT(off(id, m[middle]), 0.01) << "submap " << id;
    bent = std::max(bent, off(id, m.front()));
  }
  EXPECT_GT(bent, 0.05);  // so the test tells the two apart
}

TEST(GraphSlam, AFinishedSubmapIsHandedOutWithItsFinestLevelOnlyCropped)
{
  const Drive d = lap(4.0);
  const SlamParams p = ringParams();
  GraphSlam slam(p, false);
  int finished = 0;
  for (size_t i = 0; i < d.truth.size(); ++i)
  {
    const alandr::slam::SlamUpdateResult r = slam.update(ringScan(d, i, 0.1 * static_cast<double>(i))).front_end;
    for (const auto& s : slam.frontEnd().activeSubmaps())
    {
      EXPECT_EQ(s->map->levels(), p.map_multi_res_levels) << "the front end matches the active ones coarse to fine";
    }
    if (r.finished_submap)
    {
      // MultiResMap::keepFinestOnly (occupancy_grid_test): what the back end reads, no more.
      const alandr::grid::OccupancyGrid& g = r.finished_submap->map->finest();
      EXPECT_EQ(r.finished_submap->map->levels(), 1) << "submap " << r.finished_submap->id;
      const Eigen::AlignedBox2i known = g.knownCells();
      EXPECT_LE(known.min().maxCoeff(), 3) << "submap " << r.finished_submap->id;
      EXPECT_GE(known.max().x(), g.limits().sizeX() - 4) << "submap " << r.finished_submap->id;
      EXPECT_GE(known.max().y(), g.limits().sizeY() - 4) << "submap " << r.finished_submap->id;
      ++finished;
    }
  }
  EXPECT_GE(finished, 3);
}

TEST(GraphSlam, TheSearchWindowGrowsWithTheTravelSinceTheLastClosure)
{
  // A 2 m slip: with the odometry's 3 % the start lies outside the base window (+- 2 m) when the robot comes back
  // to it. The window grows from the last closure (a local one, at the north-east corner) to about 3.4 m there.
  const Drive d = lap(4.0, 2.0);
  SlamParams fixed = ringParams();
  fixed.loop_window_growth_per_m = 0.0;
  const LapResult narrow = run(fixed, d);
  const LapResult growing = run(ringParams(), d);
  auto end_error = [&d](const LapResult& r)
  { return std::hypot(r.final_poses.back().x - d.truth.back().x, r.final_poses.back().y - d.truth.back().y); };
  std::cout << "2 m slip: fixed window end " << end_error(narrow) << " m (" << narrow.stats.loop_closures
            << " closures); growing window end " << end_error(growing) << " m (" << growing.stats.loop_closures
            << " closures, window up to " << growing.stats.loop_window_max_m << " m)" << std::endl;
  EXPECT_GT(end_error(narrow), 1.5);
  EXPECT_DOUBLE_EQ(narrow.stats.loop_window_max_m, fixed.loop_linear_window_m);
  EXPECT_GT(growing.stats.loop_window_max_m, 3.0);
  EXPECT_LE(growing.stats.loop_window_max_m, 2.0 * fixed.loop_linear_window_m);  // loop_window_max_scale
  EXPECT_GT(growing.stats.loop_closures, 0);
  EXPECT_LT(end_error(growing), 0.15);
}

TEST(GraphSlam, ASubmapSearchedInVainIsSearchedAgainOnlyFromElsewhere)
{
  // Along the ring's straights a search finds only the two side walls (a corridor: no closure); the nodes are 0.2 m
  // apart and searched every third, so most searches of a submap come 0.6 m after its last one.
  const Drive d = lap(4.0);
  SlamParams always = ringParams();
  always.loop_retry_distance_m = 0.0;
  always.loop_retry_angle_rad = 0.0;
  const LapResult every = run(always, d);
  const LapResult retry = run(ringParams(), d);  // 1.5 m, 0.5 rad
  SlamParams never = ringParams();
  never.loop_retry_distance_m = 1e9;
  never.loop_retry_angle_rad = 1e9;
  const LapResult once = run(never, d);
  auto end_error = [&d](const LapResult& r)
  { return std::hypot(r.final_poses.back().x - d.truth.back().x, r.final_poses.back().y - d.truth.back().y); };
  std::cout << "searches (skipped), closures, end error: always " << every.stats.loop_searches << " ("
            << every.stats.loop_searches_skipped << "), " << every.stats.loop_closures << ", " << end_error(every)
            << " m; retry from 1.5 m " << retry.stats.loop_searches << " (" << retry.stats.loop_searches_skipped
            << "), " << retry.stats.loop_closures << ", " << end_error(retry) << " m; never again "
            << once.stats.loop_searches << " (" << once.stats.loop_searches_skipped << "), " << once.stats.loop_closures
            << ", " << end_error(once) << " m" << std::endl;
  EXPECT_EQ(every.stats.loop_searches_skipped, 0);
  EXPECT_GT(retry.stats.loop_searches_skipped, 0);
  EXPECT_LT(retry.stats.loop_searches, every.stats.loop_searches);
  EXPECT_LT(once.stats.loop_searches, retry.stats.loop_searches);
  // Never searching such a submap again misses the closure with the first submaps, searched in vain on the way out.
  EXPECT_GT(end_error(once), 1.0);
  // The closure at the lap's end is still found: the robot comes back to the start from far away.
  EXPECT_GT(retry.stats.loop_closures, 0);
  EXPECT_LT(end_error(retry), 0.15);
}

TEST(GraphSlam, AFalseClosureOfferedOnPurposeIsOutVoted)
{
  // The lap above; in the middle of the east straight, before the slip, a closure is offered that puts the robot
  // 3 m south of where it is, in the first submap. The lap's own closures and the front end's edges out-vote it
  // under the closures' Huber loss: the trajectory stays where the lap without it puts it.
  const Drive d = lap(4.0);
  const SlamParams p = ringParams();
  const LapResult honest = run(p, d);
  GraphSlam slam(p);
  EXPECT_FALSE(slam.addLoopClosure(0, Pose2D())) << "no scan node yet";
  bool offered = false;
  std::vector<Pose2D> online;
  for (size_t i = 0; i < d.truth.size(); ++i)
  {
    online.push_back(slam.update(ringScan(d, i, 0.1 * static_cast<double>(i))).pose);
    if (i == 240)
    {
      ASSERT_NEAR(d.truth[i].x, 9.0, 1e-9) << "on the east straight";
      EXPECT_FALSE(slam.addLoopClosure(1000, d.truth[i])) << "no such submap";
      const Pose2D wrong(d.truth[i].x, d.truth[i].y - 3.0, d.truth[i].theta);
      offered = slam.addLoopClosure(0, wrong);
    }
  }
  slam.finish();
  ASSERT_TRUE(offered);
  const std::vector<Pose2D> poses = slam.trajectory();
  const alandr::slam::GraphSlamStats st = slam.stats();
  double worst = 0.0;
  for (size_t i = 0; i < poses.size(); ++i)
  {
    worst = std::max(worst, std::hypot(poses[i].x - honest.final_poses[i].x, poses[i].y - honest.final_poses[i].y));
  }
  std::cout << "false closure offered: largest difference to the honest lap " << worst << " m, RMSE "
            << rmse(poses, d.truth) << " m (honest " << rmse(honest.final_poses, d.truth) << "), "
            << st.rejected_closures << " of " << st.loop_closures
            << " closures rejected (honest: " << honest.stats.rejected_closures << ")" << std::endl;
  EXPECT_LT(worst, 0.05);
  EXPECT_GT(st.rejected_closures, honest.stats.rejected_closures) << "the offered closure ends rejected";
  EXPECT_LT(std::hypot(poses.back().x - d.truth.back().x, poses.back().y - d.truth.back().y), 0.15);
}

TEST(GraphSlam, InTheBackgroundTheLapIsClosedToo)
{
  // The search and the optimisation in their own thread, on a copy of the graph: when they finish is up to the
  // scheduler, the result after finish() is not.
  const Drive d = lap(4.0);
  const LapResult with = run(ringParams(), d, true);
  EXPECT_GT(with.stats.loop_closures, 0);
  EXPECT_GT(with.stats.optimisations, 0);
  EXPECT_LT(std::hypot(with.final_poses.back().x - d.truth.back().x, with.final_poses.back().y - d.truth.back().y),
            0.15);
  // Destroyed while work is queued: the thread stops, nothing hangs.
  GraphSlam slam(ringParams(), true);
  for (size_t i = 0; i < 300; ++i)
  {
    slam.update(ringScan(d, i, 0.1 * static_cast<double>(i)));
  }
}

TEST(GraphSlam, WithoutSubmapsItIsTheFrontEndAlone)
{
  const Drive d = lap(0.0);
  SlamParams p = ringParams();
  p.submap_scans = 0;
  GraphSlam slam(p);
  alandr::slam::HectorSlam hector(p);
  for (size_t i = 0; i < 300; ++i)
  {
    const ScanInput in = ringScan(d, i, 0.1 * static_cast<double>(i));
    const Pose2D a = slam.update(in).pose;
    const Pose2D b = hector.update(in).pose;
    ASSERT_EQ(a.x, b.x) << "scan " << i;
    ASSERT_EQ(a.y, b.y) << "scan " << i;
    ASSERT_EQ(a.theta, b.theta) << "scan " << i;
  }
  EXPECT_EQ(slam.stats().submaps, 1);
  EXPECT_EQ(slam.stats().loop_searches, 0);
  // The composed map is that one map.
  alandr::grid::MapLimits limits;
  std::vector<float> logodds;
  slam.composeMap(limits, logodds);
  const auto& g = hector.map().finest();
  ASSERT_EQ(limits.sizeX(), g.limits().sizeX());
  ASSERT_EQ(limits.sizeY(), g.limits().sizeY());
  int differ = 0;
  for (int y = 0; y < limits.sizeY(); ++y)
  {
    for (int x = 0; x < limits.sizeX(); ++x)
    {
      differ += logodds[static_cast<size_t>(y * limits.sizeX() + x)] != g.logOdds(x, y);
    }
  }
  EXPECT_EQ(differ, 0);
}

namespace
{
struct Composed
{
  alandr::grid::MapLimits limits;
  std::vector<float> logodds;
  alandr::slam::GraphSlamStats stats;
};

/// The lap, the map composed after every 'every'-th scan (0: never) and once more after finish().
Composed composeAlong(const SlamParams& p, const Drive& d, size_t every)
{
  GraphSlam slam(p);
  Composed c;
  for (size_t i = 0; i < d.truth.size(); ++i)
  {
    slam.update(ringScan(d, i, 0.1 * static_cast<double>(i)));
    if (every > 0 && (i + 1) % every == 0)
    {
      slam.composeMap(c.limits, c.logodds);
    }
  }
  slam.finish();
  slam.composeMap(c.limits, c.logodds);
  c.stats = slam.stats();
  return c;
}

int sign(float v)
{
  return (v > 0.0f) - (v < 0.0f);
}

/// Cells whose state (unknown 0, free < 0, occupied > 0) differs; the two grids must have the same geometry.
int differingCells(const Composed& a, const Composed& b)
{
  EXPECT_EQ(a.limits.sizeX(), b.limits.sizeX());
  EXPECT_EQ(a.limits.sizeY(), b.limits.sizeY());
  EXPECT_NEAR((a.limits.origin() - b.limits.origin()).norm(), 0.0, 1e-9);
  int differ = 0;
  for (size_t i = 0; i < std::min(a.logodds.size(), b.logodds.size()); ++i)
  {
    differ += sign(a.logodds[i]) != sign(b.logodds[i]);
  }
  return differ;
}
}  // namespace

TEST(GraphSlam, TheMapKeptSummedAlongTheRunIsTheMapComposedAtTheEnd)
{
  // Composed after every 10th scan, the finished submaps are summed in as they finish and moved when a closure moves
  // them; composed only after finish(), each is summed in once at its final pose. With no tolerance the two agree.
  const Drive d = lap(4.0);
  SlamParams exact = ringParams();
  exact.map_compose_tolerance_cells = 0.0;
  const Composed along = composeAlong(exact, d, 10);
  const Composed at_end = composeAlong(exact, d, 0);
  ASSERT_GT(along.stats.loop_closures, 0) << "a closure must move the finished submaps for the test to mean anything";
  EXPECT_EQ(at_end.stats.map_placements, at_end.stats.submaps - 2) << "all but the two active ones, once each";
  EXPECT_GT(along.stats.map_placements, at_end.stats.map_placements) << "closures moved some";
  EXPECT_EQ(differingCells(along, at_end), 0);
  for (size_t i = 0; i < along.logodds.size(); ++i)
  {
    ASSERT_NEAR(along.logodds[i], at_end.logodds[i], 1e-4) << "cell " << i;
  }
  // With the default tolerance (a quarter of a cell) fewer moves, and the map hardly differs.
  const Composed tolerant = composeAlong(ringParams(), d, 10);
  EXPECT_LT(tolerant.stats.map_placements, along.stats.map_placements);
  EXPECT_LT(differingCells(tolerant, at_end), static_cast<int>(0.002 * static_cast<double>(at_end.logodds.size())));
}

TEST(GraphSlam, AMapUpdateThreadGivesTheSameLapAndMap)
{
  // map_update_thread integrates each scan while update() has returned: the poses, the closures and the composed
  // map (composed along the run, so while submaps are being written) are those of the scan thread doing it all.
  const Drive d = lap(4.0);
  SlamParams threaded = ringParams();
  threaded.map_update_thread = true;
  const LapResult a = run(ringParams(), d);
  const LapResult b = run(threaded, d);
  ASSERT_GT(a.stats.loop_closures, 0);
  EXPECT_EQ(b.stats.loop_closures, a.stats.loop_closures);
  EXPECT_EQ(b.stats.loop_searches, a.stats.loop_searches);
  ASSERT_EQ(b.final_poses.size(), a.final_poses.size());
  for (size_t i = 0; i < a.final_poses.size(); ++i)
  {
    ASSERT_EQ(b.online[i].x, a.online[i].x) << "scan " << i;
    ASSERT_EQ(b.online[i].theta, a.online[i].theta) << "scan " << i;
    ASSERT_EQ(b.final_poses[i].x, a.final_poses[i].x) << "scan " << i;
    ASSERT_EQ(b.final_poses[i].y, a.final_poses[i].y) << "scan " << i;
  }
  const Composed ca = composeAlong(ringParams(), d, 10);
  const Composed cb = composeAlong(threaded, d, 10);
  EXPECT_EQ(differingCells(ca, cb), 0);
  EXPECT_EQ(cb.logodds, ca.logodds);
  // With the back end in its thread as well (slam_node): the lap is closed.
  const LapResult c = run(threaded, d, true);
  EXPECT_GT(c.stats.loop_closures, 0);
  EXPECT_LT(std::hypot(c.final_poses.back().x - d.truth.back().x, c.final_poses.back().y - d.truth.back().y), 0.15);
}

TEST(GraphSlam, ComposingAgainWithoutChangesMovesNothing)
{
  const Drive d = lap(0.0);
  GraphSlam slam(ringParams());
  for (size_t i = 0; i < 300; ++i)
  {
    slam.update(ringScan(d, i, 0.1 * static_cast<double>(i)));
  }
  alandr::grid::MapLimits a, b;
  std::vector<float> la, lb;
  slam.composeMap(a, la);
  const int placements = slam.stats().map_placements;
  EXPECT_GT(placements, 0);
  slam.composeMap(b, lb);
  EXPECT_EQ(slam.stats().map_placements, placements);
  EXPECT_EQ(la, lb);
}

TEST(GraphSlam, ATimeJumpKeepsThePosesSoFarAndStartsAgain)
{
  const Drive d = lap(0.0);
  GraphSlam slam(ringParams());
  std::vector<Pose2D> before;
  for (size_t i = 0; i < 200; ++i)
  {
    if (i == 150)
    {
      before = slam.trajectory();
    }
    // At scan 150 the clock goes back 85 s.
    const auto u = slam.update(ringScan(d, i, (i < 150 ? 100.0 : 0.0) + 0.1 * static_cast<double>(i)));
    EXPECT_EQ(u.front_end.status == alandr::slam::UpdateStatus::RESET_TIME_JUMP, i == 150) << "scan " << i;
  }
  const auto poses = slam.trajectory();
  ASSERT_EQ(poses.size(), 200u);
  for (size_t i = 0; i < 150; ++i)
  {
    EXPECT_EQ(poses[i].x, before[i].x) << "scan " << i;
    EXPECT_EQ(poses[i].y, before[i].y) << "scan " << i;
  }
  // The new map starts at the start pose again, as the front end's does.
  EXPECT_NEAR(poses[150].x, -9.0, 1e-9);
  EXPECT_NEAR(poses[150].y, -5.0, 1e-9);
}
