// SPDX-License-Identifier: BSD-3-Clause
// HectorSlam processor: tracking with noisy odometry in a synthetic room, the initial pose, map update thresholds,
// pause, too few points, time jumping back (reset) versus small backsteps (kept), map growth reported, the heading
// correction limit on a turn, the same poses whatever the map or submap size, submaps (two active, each full after
// twice submap_scans updates, handed out once), the same poses and maps with the map updates in a thread, bad params.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "alandr/slam/hector_slam.h"
#include "alandr/slam/slam_params_io.h"
#include "test_worlds.h"

using alandr::Pose2D;
using alandr::slam::HectorSlam;
using alandr::slam::ScanInput;
using alandr::slam::SlamParams;
using alandr::slam::UpdateStatus;

namespace
{
SlamParams smallParams()
{
  // The dense-scan setup of config/slam.yaml (360 beams at 10 Hz here): hector's raw-probability matching.
  SlamParams p;
  p.map_size = 256;
  p.match_smoothed_from_level = 3;
  p.match_iterations = {10, 10, 10};
  p.match_rotation_search = 0.0;
  p.prior_weight_trans = 100.0;
  p.map_update_distance_thresh = 0.1;
  p.map_update_angle_thresh = 0.1;
  return p;
}

ScanInput scanAt(const Pose2D& truth, const Pose2D& odom, double t)
{
  ScanInput in;
  in.stamp = t;
  in.points_base = alandr_test::simulateScan(alandr_test::roomWorld(), truth);
  in.has_odom = true;
  in.odom_pose = odom;
  return in;
}

/// A 180-degree lidar reaching 8 m round the 10 m x 8 m room in 0.6 m steps and 45-degree turns with noisy odometry
/// (the SICK file's defaults).
SlamParams roomRoundParams()
{
  SlamParams p;
  p.laser_max_dist = 8.0;
  p.initial_pose = Pose2D(-3.8, -3.0, 0.0);
  return p;
}

struct RoomRound
{
  std::vector<alandr::slam::SlamUpdateResult> results;
  int grown = 0;  ///< results reporting a growth
};

RoomRound roundTheRoom(HectorSlam& slam)
{
  std::mt19937 rng(5);
  std::normal_distribution<double> n_t(0.0, 0.01), n_r(0.0, 0.01);
  Pose2D truth = slam.params().initial_pose, odom;
  RoomRound round;
  for (int k = 0; k < 80; ++k)
  {
    ScanInput in;
    in.stamp = 0.5 * k;
    in.points_base = alandr_test::simulateScan(alandr_test::roomWorld(), truth, 180, M_PI * 179.0 / 180.0, 8.0);
    in.has_odom = true;
    in.odom_pose = odom;
    round.results.push_back(slam.update(in));
    round.grown += round.results.back().extent.grown ? 1 : 0;
    // Anticlockwise: twelve steps along a wall, then a quarter turn in two 45-degree steps.
    const bool turn = (k % 14) >= 12;
    const Pose2D step = turn ? Pose2D(0.1, 0.0, M_PI / 4.0) : Pose2D(0.6, 0.0, 0.0);
    truth = compose(truth, step);
    odom = compose(odom, Pose2D(step.x * 1.03 + n_t(rng), n_t(rng), step.theta + n_r(rng)));
  }
  return round;
}
}  // namespace

TEST(HectorSlam, TracksARouteWithNoisyOdometryFromANonZeroYawStart)
{
  SlamParams p = smallParams();
  const Pose2D start(-3.5123, -3.0377, 0.6);
  p.initial_pose = start;
  HectorSlam slam(p);
  std::mt19937 rng(42);
  std::normal_distribution<double> n_t(0.0, 0.005), n_r(0.0, 0.005);
  Pose2D truth = start, odom(10.0, -4.0, 2.0);  // odom frame unrelated to the map frame
  double max_err = 0.0, max_rot = 0.0, first_err = 0.0, sq = 0.0;
  const Pose2D step(0.05, 0.0, 0.02);
  for (int k = 0; k < 150; ++k)
  {
    const auto r = slam.update(scanAt(truth, odom, 0.1 * k));
    const double e = std::hypot(r.pose.x - truth.x, r.pose.y - truth.y);
    sq += e * e;
    // The first scans match against a map made of one or two scans; judge the steady state separately.
    (k < 5 ? first_err : max_err) = std::max(k < 5 ? first_err : max_err, e);
    max_rot = std::max(max_rot, std::abs(alandr::angleDiff(r.pose.theta, truth.theta)));
    truth = compose(truth, step);
    odom = compose(odom, Pose2D(step.x * 1.05 + n_t(rng), n_t(rng), step.theta + n_r(rng)));  // 5 % scale error
  }
  EXPECT_LT(first_err, 0.08) << "position error in the first five scans";
  EXPECT_LT(max_err, 0.07) << "position error along the route after five scans";
  EXPECT_LT(std::sqrt(sq / 150.0), 0.03) << "RMS position error";
  EXPECT_LT(max_rot, alandr::deg2rad(1.0)) << "heading error along the route";
  EXPECT_GT(slam.mapUpdates(), 10);
}

TEST(HectorSlam, SubmapsTakeTwiceSubmapScansUpdatesAndTwoAreActive)
{
  SlamParams p = smallParams();
  p.submap_scans = 4;
  p.submap_size = 128;
  HectorSlam slam(p);
  std::mt19937 rng(7);
  std::normal_distribution<double> n_t(0.0, 0.005);
  Pose2D truth(-3.0, -3.0, 0.5), odom;
  p.initial_pose = truth;
  slam.reset(truth);
  std::vector<int> finished;
  double max_err = 0.0;
  const Pose2D step(0.05, 0.0, 0.02);
  for (int k = 0; k < 150; ++k)
  {
    const auto r = slam.update(scanAt(truth, odom, 0.1 * k));
    ASSERT_LE(slam.activeSubmaps().size(), 2u);
    if (r.map_updated)
    {
      // Each update goes into every active submap: one at the start, then two.
      EXPECT_EQ(r.inserted_into.size(), finished.empty() && slam.mapUpdates() <= 4 ? 1u : 2u) << "scan " << k;
    }
    if (r.finished_submap)
    {
      EXPECT_EQ(r.finished_submap->updates, 8);
      finished.push_back(r.finished_submap->id);
    }
    // The front end matches against the older active submap, which always holds at least submap_scans updates.
    if (slam.mapUpdates() > 4)
    {
      EXPECT_GE(slam.activeSubmaps().front()->updates, 4);
    }
    if (k >= 5)
    {
      max_err = std::max(max_err, std::hypot(r.pose.x - truth.x, r.pose.y - truth.y));
    }
    truth = compose(truth, step);
    odom = compose(odom, Pose2D(step.x * 1.05 + n_t(rng), n_t(rng), step.theta));
  }
  ASSERT_GE(finished.size(), 3u);
  for (size_t i = 0; i < finished.size(); ++i)
  {
    EXPECT_EQ(finished[i], static_cast<int>(i)) << "submaps finish in order, each once";
  }
  EXPECT_LT(max_err, 0.07) << "tracking against submaps";
  // A submap's frame sits at the robot's position when it started, heading 0.
  EXPECT_EQ(slam.activeSubmaps().front()->origin.theta, 0.0);
}

TEST(HectorSlam, MapUpdatesOnlyAfterThresholds)
{
  SlamParams p = smallParams();
  p.map_update_distance_thresh = 0.4;
  p.map_update_angle_thresh = 0.9;
  HectorSlam slam(p);
  Pose2D truth(0, 0, 0);
  int updates = 0;
  for (int k = 0; k < 10; ++k)  // 10 x 3 cm = 0.27 m < 0.4 m
  {
    updates += slam.update(scanAt(truth, truth, k)).map_updated;
    truth = compose(truth, Pose2D(0.03, 0, 0));
  }
  EXPECT_EQ(updates, 1) << "only the first scan initialises the map";
  for (int k = 10; k < 20; ++k)
  {
    updates += slam.update(scanAt(truth, truth, k)).map_updated;
    truth = compose(truth, Pose2D(0.03, 0, 0));
  }
  EXPECT_EQ(updates, 2) << "one more update after 0.4 m";
}

TEST(HectorSlam, PauseFreezesTheMapButTracksThePose)
{
  HectorSlam slam(smallParams());
  Pose2D truth(0, 0, 0);
  slam.update(scanAt(truth, truth, 0));
  slam.setPaused(true);
  for (int k = 1; k < 10; ++k)
  {
    truth = compose(truth, Pose2D(0.05, 0, 0.05));
    const auto r = slam.update(scanAt(truth, truth, k));
    EXPECT_EQ(r.status, UpdateStatus::PAUSED);
    EXPECT_FALSE(r.map_updated);
    EXPECT_NEAR(r.pose.x, truth.x, 0.03);
  }
  EXPECT_EQ(slam.mapUpdates(), 1);
}

TEST(HectorSlam, TooFewPointsKeepsTheOdometryPrediction)
{
  HectorSlam slam(smallParams());
  slam.update(scanAt(Pose2D(), Pose2D(), 0));
  ScanInput empty;
  empty.stamp = 1.0;
  empty.has_odom = true;
  empty.odom_pose = Pose2D(0.2, 0.0, 0.1);
  const auto r = slam.update(empty);
  EXPECT_EQ(r.status, UpdateStatus::TOO_FEW_POINTS);
  EXPECT_FALSE(r.message.empty());
  EXPECT_NEAR(r.pose.x, 0.2, 1e-9);
  EXPECT_NEAR(r.pose.theta, 0.1, 1e-9);
}

TEST(HectorSlam, TimeJumpingBackResetsButSmallBackstepsDoNot)
{
  SlamParams p = smallParams();
  p.initial_pose = Pose2D(1.0, 0.5, 0.3);
  HectorSlam slam(p);
  Pose2D truth = p.initial_pose;
  for (int k = 0; k < 5; ++k)
  {
    slam.update(scanAt(truth, truth, 100.0 + k));
    truth = compose(truth, Pose2D(0.15, 0, 0));
  }
  const auto small = slam.update(scanAt(truth, truth, 103.9));  // 0.1 s back (the Intel log does this)
  EXPECT_NE(small.status, UpdateStatus::RESET_TIME_JUMP);
  const auto jump = slam.update(scanAt(p.initial_pose, Pose2D(), 50.0));  // a looping bag
  EXPECT_EQ(jump.status, UpdateStatus::RESET_TIME_JUMP);
  EXPECT_NE(jump.message.find("time jumped back"), std::string::npos) << jump.message;
  EXPECT_NEAR(jump.pose.x, 1.0, 1e-9) << "restarted at the initial pose";
  EXPECT_NEAR(jump.pose.theta, 0.3, 1e-9);
  EXPECT_EQ(slam.mapUpdates(), 1) << "the new map holds only this scan";
}

TEST(HectorSlam, GrowingMapIsReported)
{
  SlamParams p = smallParams();
  p.map_size = 64;  // 3.2 m: the 10 m room does not fit
  HectorSlam slam(p);
  const auto r = slam.update(scanAt(Pose2D(), Pose2D(), 0));
  EXPECT_TRUE(r.extent.grown);
  EXPECT_NE(r.message.find("map grown"), std::string::npos) << r.message;
  EXPECT_EQ(r.extent.points_outside, 0);
  p.map_grow = false;
  HectorSlam fixed(p);
  const auto f = fixed.update(scanAt(Pose2D(), Pose2D(), 0));
  EXPECT_TRUE(f.extent.near_edge);
  EXPECT_NE(f.message.find("near the map edge"), std::string::npos) << f.message;
}

TEST(HectorSlam, TheTrajectoryDoesNotDependOnTheMapSize)
{
  // roundTheRoom (the SICK file's defaults: smoothed coarse levels, heading seeds, like the sparse real logs): each
  // scan sees walls beyond a small map's edge. A map that has to grow and one that holds the room from the start
  // must give the same poses (up to rounding): outside the grid is unknown, as an unknown cell inside is. It scored
  // 0.5 on the smoothed levels, where an unknown cell scores 0, so a heading seed that pushed points off the grid could
  // win (submaps here: 0.29 m apart; ACES with map_size 512: 3.13 m ATE instead of 1.41 m).
  auto run = [](bool submaps, int size)
  {
    SlamParams p = roomRoundParams();
    if (submaps)
    {
      p.submap_scans = 10;
      p.submap_size = size;
    }
    else
    {
      p.map_size = size;
    }
    HectorSlam slam(p);
    const RoomRound r = roundTheRoom(slam);
    std::vector<Pose2D> poses;
    for (const auto& u : r.results)
    {
      poses.push_back(u.pose);
    }
    return std::make_pair(poses, r.grown);
  };
  for (const bool submaps : {false, true})
  {
    const auto small = run(submaps, 32);
    const auto large = run(submaps, 1024);
    EXPECT_GT(small.second, 3) << "the small map grows";
    EXPECT_EQ(large.second, 0) << "the large map holds the room";
    ASSERT_EQ(small.first.size(), large.first.size());
    double worst = 0.0;
    for (size_t k = 0; k < small.first.size(); ++k)
    {
      const Pose2D& a = small.first[k];
      const Pose2D& b = large.first[k];
      worst = std::max({worst, std::hypot(a.x - b.x, a.y - b.y), std::abs(alandr::angleDiff(a.theta, b.theta))});
    }
    EXPECT_LT(worst, 1e-9) << (submaps ? "submaps" : "one map") << ": sizes 32 and 1024 (m or rad)";
  }
}

TEST(HectorSlam, ResetWithPoseRestarts)
{
  HectorSlam slam(smallParams());
  slam.update(scanAt(Pose2D(), Pose2D(), 0));
  slam.reset(Pose2D(2.0, -1.0, 1.0));
  EXPECT_EQ(slam.mapUpdates(), 0);
  const auto r = slam.update(scanAt(Pose2D(2.0, -1.0, 1.0), Pose2D(5, 5, 0), 1));
  EXPECT_EQ(r.status, UpdateStatus::FIRST_SCAN);
  EXPECT_NEAR(r.pose.x, 2.0, 1e-9);
}

TEST(HectorSlam, StillOdometryHoldsTheTranslationOnlyWithTheStillPrior)
{
  // The scans say the robot slid 4 cm along x while the odometry says it only turned on the spot (what a narrow,
  // degenerate view does to a matcher): with prior_weight_trans_still the odometry's "no translation" wins; without
  // it the match follows the scans. Once the odometry moves, the ordinary prior applies again.
  for (const double still_weight : {0.0, 1e7})
  {
    SlamParams p = smallParams();
    p.prior_weight_trans_still = still_weight;
    HectorSlam slam(p);
    slam.update(scanAt(Pose2D(), Pose2D(), 0.0));
    Pose2D last;
    for (int k = 1; k <= 8; ++k)
    {
      last = slam.update(scanAt(Pose2D(0.005 * k, 0.0, 0.02 * k), Pose2D(0.0, 0.0, 0.02 * k), 0.1 * k)).pose;
    }
    if (still_weight > 0.0)
    {
      EXPECT_LT(std::hypot(last.x, last.y), 0.002) << "held at the odometry's position";
    }
    else
    {
      EXPECT_NEAR(last.x, 0.04, 0.01) << "followed the scans";
    }
    EXPECT_NEAR(last.theta, 0.16, alandr::deg2rad(0.5));
    // now the odometry reports motion (1 cm per scan, under the scans' 2 cm): the scans win again
    Pose2D truth(last.x, 0.0, 0.16), odom(0.0, 0.0, 0.16);
    for (int k = 1; k <= 5; ++k)
    {
      truth = compose(truth, Pose2D(0.02, 0.0, 0.0));
      odom = compose(odom, Pose2D(0.01, 0.0, 0.0));
      last = slam.update(scanAt(truth, odom, 1.0 + 0.1 * k)).pose;
    }
    EXPECT_LT(std::hypot(last.x - truth.x, last.y - truth.y), 0.01) << "weight " << still_weight;
  }
}

TEST(HectorSlam, HeadingCorrectionLimitGrowsWithTheOdometryTurn)
{
  // A turn on the spot of 0.9 rad that the odometry reports as 0.6 rad (sparse scans, a slipping wheel): the match
  // corrects the heading by 0.3 rad, more than match_max_correction_rad (0.25). Without the per-rad term the right
  // match is rejected and the odometry's heading kept; with it (0.25 + 0.5 * 0.6 rad) the match is taken.
  for (const double per_rad : {0.0, 0.5})
  {
    SlamParams p;  // the sparse-log defaults: heading seeds on the coarsest level
    p.map_size = 256;
    p.match_max_correction_rad_per_rad = per_rad;
    HectorSlam slam(p);
    slam.update(scanAt(Pose2D(), Pose2D(), 0.0));
    const auto r = slam.update(scanAt(Pose2D(0.0, 0.0, 0.9), Pose2D(0.0, 0.0, 0.6), 0.1));
    if (per_rad > 0.0)
    {
      EXPECT_EQ(r.status, UpdateStatus::MATCHED) << r.message;
      EXPECT_NEAR(r.pose.theta, 0.9, alandr::deg2rad(1.0));
    }
    else
    {
      EXPECT_EQ(r.status, UpdateStatus::REJECTED_MATCH) << r.message;
      EXPECT_NEAR(r.pose.theta, 0.6, 1e-9) << "the odometry's heading is kept";
    }
  }
}

TEST(SlamParams, BadValuesNameTheParameter)
{
  SlamParams p;
  p.map_resolution = -1.0;
  try
  {
    HectorSlam s(p);
    FAIL() << "expected std::invalid_argument";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("map_resolution"), std::string::npos) << e.what();
  }
  SlamParams q;
  EXPECT_THROW(alandr::slam::setSlamParam(q, "map_size", "lots"), std::invalid_argument);
  EXPECT_THROW(alandr::slam::setSlamParam(q, "initial_pose", "[1, 2]"), std::invalid_argument);
  EXPECT_FALSE(alandr::slam::setSlamParam(q, "no_such_param", "1"));
  EXPECT_TRUE(alandr::slam::setSlamParam(q, "match_iterations", "[7, 4, 2]"));
  EXPECT_EQ(q.match_iterations, (std::vector<int>{7, 4, 2}));
  EXPECT_TRUE(alandr::slam::setSlamParam(q, "initial_pose", "[1.5, -2, 0.5]"));
  EXPECT_NEAR(q.initial_pose.y, -2.0, 1e-12);
}

TEST(SlamParams, TheSick180FileSetsEveryParameterToTheBenchDefaults)
{
  // config/slam_sick180.yaml is what slam_bench --carmen runs (SlamParams' defaults), so that a real log replayed
  // through slam_node is mapped as the bench maps it; config/slam.yaml is the simulated Hokuyo's. Loaded over the
  // other file, each must give its own values for every parameter but the start pose (a launch argument).
  using alandr::slam::loadSlamParams;
  using alandr::slam::slamParamText;
  const std::string sick = std::string(ALANDR_CONFIG_DIR) + "/slam_sick180.yaml";
  const std::string sim = std::string(ALANDR_CONFIG_DIR) + "/slam.yaml";
  std::vector<std::string> ignored;
  const SlamParams sick_over_sim = loadSlamParams(sick, loadSlamParams(sim, SlamParams()), &ignored);
  EXPECT_EQ(ignored, std::vector<std::string>({"map_pub_period"})) << "slam_node's own parameters only";
  const auto file = alandr::slam::readFlatYaml(sick);
  const SlamParams defaults;
  for (const std::string& name : alandr::slam::slamParamNames())
  {
    if (name == "initial_pose")
    {
      EXPECT_EQ(file.count(name), 0u);
      continue;
    }
    EXPECT_EQ(file.count(name), 1u) << name << " missing from " << sick;
    EXPECT_EQ(slamParamText(sick_over_sim, name), slamParamText(defaults, name)) << name;
  }
  // The two files differ where the sensors do (range, heading search, iterations), so the choice matters.
  const SlamParams sim_params = loadSlamParams(sim, SlamParams());
  EXPECT_NE(slamParamText(sim_params, "laser_max_dist"), slamParamText(defaults, "laser_max_dist"));
  EXPECT_NE(slamParamText(sim_params, "match_iterations"), slamParamText(defaults, "match_iterations"));
  // The text reads back exactly.
  SlamParams q;
  ASSERT_TRUE(alandr::slam::setSlamParam(q, "prior_still_trans_m", slamParamText(defaults, "prior_still_trans_m")));
  EXPECT_EQ(q.prior_still_trans_m, defaults.prior_still_trans_m);
  EXPECT_EQ(slamParamText(defaults, "match_iterations"), "[6, 4, 4]");
  EXPECT_THROW(slamParamText(defaults, "no_such_param"), std::invalid_argument);
}

TEST(HectorSlam, AMapUpdateThreadGivesTheSamePosesAndMaps)
{
  // With map_update_thread the scan is integrated (and a new submap's grid made) while update() has returned; the
  // next update() waits for it. Small maps that grow, with and without submaps: the same poses, results and maps.
  for (const bool submaps : {false, true})
  {
    SlamParams p = roomRoundParams();
    p.map_size = 32;
    p.submap_scans = submaps ? 10 : 0;
    p.submap_size = 32;
    HectorSlam inline_slam(p);
    p.map_update_thread = true;
    HectorSlam threaded(p);
    const RoomRound a = roundTheRoom(inline_slam);
    const RoomRound b = roundTheRoom(threaded);
    const std::string what = submaps ? "submaps" : "one map";
    int finished = 0;
    for (size_t k = 0; k < a.results.size(); ++k)
    {
      const auto& ra = a.results[k];
      const auto& rb = b.results[k];
      ASSERT_EQ(rb.pose.x, ra.pose.x) << what << ", scan " << k;
      ASSERT_EQ(rb.pose.y, ra.pose.y) << what << ", scan " << k;
      ASSERT_EQ(rb.pose.theta, ra.pose.theta) << what << ", scan " << k;
      EXPECT_EQ(rb.status, ra.status) << what << ", scan " << k;
      EXPECT_EQ(rb.map_updated, ra.map_updated) << what << ", scan " << k;
      EXPECT_EQ(rb.inserted_into, ra.inserted_into) << what << ", scan " << k;
      ASSERT_EQ(rb.finished_submap == nullptr, ra.finished_submap == nullptr) << what << ", scan " << k;
      if (ra.finished_submap)
      {
        EXPECT_EQ(rb.finished_submap->id, ra.finished_submap->id);
        ++finished;
      }
    }
    EXPECT_EQ(finished > 0, submaps) << what;
    // A growth is reported with the update that made it, or with the thread one scan later.
    EXPECT_GT(a.grown, 3) << what;
    EXPECT_EQ(b.grown + (a.results.back().extent.grown ? 1 : 0), a.grown) << what;
    threaded.waitForMapUpdate();
    EXPECT_EQ(threaded.mapGrowths(), inline_slam.mapGrowths()) << what;
    EXPECT_EQ(inline_slam.mapUpdateThreadCpuMs(), 0.0);
    EXPECT_GT(threaded.mapUpdateThreadCpuMs(), 0.0);
    ASSERT_EQ(threaded.activeSubmaps().size(), inline_slam.activeSubmaps().size());
    for (size_t i = 0; i < inline_slam.activeSubmaps().size(); ++i)
    {
      const auto& ga = inline_slam.activeSubmaps()[i]->map->finest();
      const auto& gb = threaded.activeSubmaps()[i]->map->finest();
      ASSERT_EQ(gb.limits().sizeX(), ga.limits().sizeX()) << what;
      ASSERT_EQ(gb.limits().sizeY(), ga.limits().sizeY()) << what;
      EXPECT_EQ(gb.limits().origin(), ga.limits().origin()) << what;
      int differ = 0;
      for (int y = 0; y < ga.limits().sizeY(); ++y)
      {
        for (int x = 0; x < ga.limits().sizeX(); ++x)
        {
          differ += ga.logOdds(x, y) != gb.logOdds(x, y);
        }
      }
      EXPECT_EQ(differ, 0) << what << ": cells of active submap " << i;
    }
  }
}
