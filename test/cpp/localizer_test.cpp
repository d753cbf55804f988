// SPDX-License-Identifier: BSD-3-Clause
// The ROS-free localiser end to end on a synthetic room and corridor: tracking with drifting odometry, turning on the
// spot while the base slides, odometry that reports driving on while the base backs up, scans from elsewhere in a
// dense drive (issue 18), global localisation, update gating, and scans with NaN / inf / wrong length / out-of-range
// values and time going backwards. Plus the reference map builder of the bench.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "alandr/localization/localizer.h"
#include "alandr/localization/reference_map.h"
#include "alandr/localization/real_log_params.h"

namespace
{
using alandr::PI;
using alandr::Pose2D;
using alandr::localization::Localizer;
using alandr::localization::LocalizerParams;
using alandr::localization::RangeScan;
using alandr::localization::ScanOutcome;
using alandr::maps::OccupancyMap;

constexpr double RANGE_MAX = 8.0;

/// Sets the cells whose centres lie in [x0, x1] x [y0, y1] to `value` (100: occupied; 0 clears them again).
void fillBox(OccupancyMap& map, double x0, double y0, double x1, double y1, int8_t value = 100)
{
  for (int cy = 0; cy < map.height; ++cy)
  {
    for (int cx = 0; cx < map.width; ++cx)
    {
      const Eigen::Vector2d c = map.cellCenter(cx, cy);
      if (c.x() >= x0 && c.x() <= x1 && c.y() >= y0 && c.y() <= y1)
      {
        map.data[static_cast<size_t>(cy) * map.width + cx] = value;
      }
    }
  }
}

/// A free grid of width x height cells of 0.05 m with its origin at (-1, -1).
OccupancyMap freeGrid(int width, int height)
{
  OccupancyMap map;
  map.resolution = 0.05;
  map.origin = Pose2D(-1.0, -1.0, 0.0);
  map.width = width;
  map.height = height;
  map.data.assign(static_cast<size_t>(width) * height, 0);
  return map;
}

/// An 8 m x 6 m room (0.05 m cells, origin at (-1, -1)) with walls and three asymmetric obstacles.
OccupancyMap room()
{
  OccupancyMap map = freeGrid(180, 140);
  fillBox(map, -1.0, -1.0, 7.95, -0.9);
  fillBox(map, -1.0, 5.9, 7.95, 6.0);
  fillBox(map, -1.0, -1.0, -0.9, 6.0);
  fillBox(map, 7.85, -1.0, 7.95, 6.0);
  fillBox(map, 2.0, 1.5, 2.6, 2.3);
  fillBox(map, 5.0, 3.5, 5.3, 5.9);
  fillBox(map, 0.0, 4.0, 0.9, 4.4);
  return map;
}

/// Ranges seen from the laser at `pose` (laser = base here), by stepping each ray in quarter cells; the surface is
/// taken half a cell behind the occupied cell's entry, inside the cell, as a mapped wall's endpoints lie.
RangeScan simulate(const OccupancyMap& map, const Pose2D& pose, double stamp, int beams = 181)
{
  RangeScan scan;
  scan.stamp = stamp;
  scan.range_min = 0.05;
  scan.range_max = RANGE_MAX;
  for (int i = 0; i < beams; ++i)
  {
    const double a = -PI / 2 + PI * i / (beams - 1);
    double r = std::numeric_limits<double>::infinity();
    for (double d = 0.0; d < RANGE_MAX; d += map.resolution / 4)
    {
      int cx, cy;
      map.worldToCell(alandr::transformPoint(pose, Eigen::Vector2d(d * std::cos(a), d * std::sin(a))), cx, cy);
      if (!map.contains(cx, cy) || map.at(cx, cy) > 50)
      {
        r = d + map.resolution / 2;
        break;
      }
    }
    scan.angles.push_back(a);
    scan.ranges.push_back(r);
  }
  return scan;
}

/// A loop around the central obstacle, 2 cm / 10 Hz steps.
std::vector<Pose2D> loopPath()
{
  std::vector<Pose2D> path;
  const std::vector<Eigen::Vector2d> corners = {{0.5, 0.5}, {6.5, 0.5}, {6.5, 3.0}, {3.5, 3.2}, {0.5, 3.0}, {0.5, 0.5}};
  for (size_t k = 0; k + 1 < corners.size(); ++k)
  {
    const Eigen::Vector2d a = corners[k], b = corners[k + 1];
    const double heading = std::atan2(b.y() - a.y(), b.x() - a.x());
    if (!path.empty())
    {
      // Turn in place towards the next leg.
      const double start = path.back().theta;
      const double turn = alandr::angleDiff(heading, start);
      for (int i = 1; i <= 10; ++i)
      {
        path.emplace_back(a.x(), a.y(), alandr::normalizeAngle(start + turn * i / 10.0));
      }
    }
    const int steps = static_cast<int>((b - a).norm() / 0.02);
    for (int i = 0; i <= steps; ++i)
    {
      const Eigen::Vector2d p = a + (b - a) * i / steps;
      path.emplace_back(p.x(), p.y(), heading);
    }
  }
  return path;
}

/// Odometry that drifts: 3 % too long, 2 % too much rotation, plus a small random walk.
std::vector<Pose2D> driftingOdometry(const std::vector<Pose2D>& truth, std::mt19937& rng)
{
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Pose2D> odom = {Pose2D(10.0, -3.0, 1.0)};  // any odom frame
  for (size_t i = 1; i < truth.size(); ++i)
  {
    Pose2D d = between(truth[i - 1], truth[i]);
    d = Pose2D(d.x * 1.03 + 0.002 * n(rng), d.y, d.theta * 1.02 + 0.002 * n(rng));
    odom.push_back(compose(odom.back(), d));
  }
  return odom;
}

/// Tracking settings for the synthetic room below (a 10 Hz lidar with centimetre noise and good odometry). Not
/// config/localizer.yaml's: amcl's 5000 particles at most (the file: 10000, for scene1's global localisation) and
/// the core's recovery dead band (0.7; the file: 0.3).
LocalizerParams trackingParams()
{
  LocalizerParams p;
  p.min_particles = 300;
  p.max_particles = 5000;
  p.update_min_d = 0.05;
  p.update_min_a = 0.05;
  p.resample_interval = 1;
  p.recovery_alpha_slow = 0.001;
  p.recovery_alpha_fast = 0.1;
  p.laser_model_type = "likelihood_field_prob";
  p.laser_max_beams = 60;
  p.laser_z_hit = 0.9;
  p.laser_z_rand = 0.1;
  p.laser_sigma_hit = 0.1;
  p.laser_sigma_hit_max = 0.5;
  p.odom_alpha1 = 0.1;
  p.odom_alpha2 = 0.05;
  p.odom_alpha3 = 0.05;
  p.odom_alpha4 = 0.05;
  return p;
}

/// The turn-on-the-spot stretch of issue 18 at a sparse log's rate (0.5 m between scans): the robot drives into the
/// top left corner of room() (walls 0.5 m to the left and 0.75 m above, the obstacle at x 0-0.9, y 4.0-4.4 below to
/// the right; median range 0.5-1.3 m while turning), turns on the spot for ten scans by +-20-60 deg each while the
/// odometry reports a translation of exactly 0 and the true base drifts 10 cm per scan in a random direction, then
/// drives back out.
struct TurnCase
{
  std::vector<Pose2D> truth, odom;
  size_t turn_begin = 0, turn_end = 0;  ///< scans [turn_begin, turn_end) are the turns
};

TurnCase turnOnTheSpot(std::mt19937& rng, double drift_m)
{
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  TurnCase c;
  c.truth.emplace_back(3.0, 5.15, PI);
  c.odom.emplace_back(3.0, -2.0, 0.5);  // any odom frame
  auto add = [&c](const Pose2D& truth, const Pose2D& odom_delta)
  {
    c.truth.push_back(truth);
    c.odom.push_back(compose(c.odom.back(), odom_delta));
  };
  // In: 0.5 m per scan, the odometry 3 % long with a little heading noise.
  auto drive = [&](double to_x)
  {
    while (std::abs(c.truth.back().x - to_x) > 0.25)
    {
      add(compose(c.truth.back(), Pose2D(0.5, 0.0, 0.0)), Pose2D(0.5 * 1.03, 0.0, 0.01 * n(rng)));
    }
  };
  drive(-0.4);
  c.turn_begin = c.truth.size();
  for (int k = 0; k < 10; ++k)
  {
    const double turn = (u(rng) < 0.5 ? -1.0 : 1.0) * (20.0 + 40.0 * u(rng)) * PI / 180;
    Pose2D next;
    do  // stay 0.25 m clear of the walls
    {
      const double dir = 2.0 * PI * u(rng);
      next = Pose2D(c.truth.back().x + drift_m * std::cos(dir), c.truth.back().y + drift_m * std::sin(dir),
                    alandr::normalizeAngle(c.truth.back().theta + turn));
    } while (next.x < -0.65 || next.x > 0.3 || next.y < 4.85 || next.y > 5.6);
    add(next, Pose2D(0.0, 0.0, turn * 1.02 + 0.01 * n(rng)));
  }
  c.turn_end = c.truth.size();
  // Out: turn towards +x (in place too), then 0.5 m per scan.
  const Pose2D last = c.truth.back();
  add(Pose2D(last.x, last.y, 0.0), Pose2D(0.0, 0.0, alandr::angleDiff(0.0, last.theta)));
  drive(3.0);
  return c;
}

/// A 24 m x 3 m corridor (0.05 m cells) with door niches and boxes at irregular places along it, so that a position
/// along it is told by what is near, as in a building's hallway.
OccupancyMap corridor()
{
  OccupancyMap map = freeGrid(500, 100);
  fillBox(map, -1.0, -1.0, 23.95, -0.5);  // the walls: y -0.5 and 2.5 (1 m of solid behind them, for the niches)
  fillBox(map, -1.0, 2.5, 23.95, 3.95);
  fillBox(map, -1.0, -1.0, -0.5, 3.95);
  fillBox(map, 23.5, -1.0, 23.95, 3.95);
  const std::vector<std::pair<double, double>> niches_low = {{1.5, 2.4}, {6.2, 7.0}, {12.8, 13.9}, {19.1, 19.8}};
  const std::vector<std::pair<double, double>> niches_high = {{3.6, 4.6}, {9.4, 10.1}, {16.0, 17.2}, {21.3, 22.0}};
  for (const auto& n : niches_low)
  {
    fillBox(map, n.first, -0.9, n.second, -0.51, 0);  // a niche 0.4 m deep into the lower wall (centres below -0.5)
  }
  for (const auto& n : niches_high)
  {
    fillBox(map, n.first, 2.51, n.second, 2.9, 0);  // and into the upper one (centres above 2.5)
  }
  fillBox(map, 5.0, -0.5, 5.4, 0.0);
  fillBox(map, 11.0, 2.0, 11.6, 2.5);
  fillBox(map, 18.0, -0.5, 18.3, 0.2);
  return map;
}

RangeScan noisy(RangeScan scan, std::mt19937& rng, double sigma)
{
  std::normal_distribution<double> n(0.0, sigma);
  for (double& r : scan.ranges)
  {
    r += std::isfinite(r) ? n(rng) : 0.0;
  }
  return scan;
}
}  // namespace

TEST(Localizer, TracksWithDriftingOdometryFromTheInitialPose)
{
  const OccupancyMap map = room();
  const std::vector<Pose2D> truth = loopPath();
  std::mt19937 rng(42);
  const std::vector<Pose2D> odom = driftingOdometry(truth, rng);
  Localizer loc(map, trackingParams(), std::mt19937(42));
  loc.setInitialPose(compose(truth[0], Pose2D(0.1, -0.1, 0.05)), Eigen::Vector3d(0.04, 0.04, 0.01).asDiagonal());
  int updates = 0;
  double max_err = 0.0, max_heading_err = 0.0;
  for (size_t i = 0; i < truth.size(); ++i)
  {
    const ScanOutcome out = loc.processScan(simulate(map, truth[i], 0.1 * i), odom[i]);
    ASSERT_NE(out.status, ScanOutcome::Status::REJECTED) << out.message;
    updates += out.status == ScanOutcome::Status::UPDATED;
    if (i > 50)  // after settling
    {
      max_err = std::max(max_err, std::hypot(out.pose.x - truth[i].x, out.pose.y - truth[i].y));
      max_heading_err = std::max(max_heading_err, std::abs(alandr::angleDiff(out.pose.theta, truth[i].theta)));
    }
  }
  EXPECT_LT(max_err, 0.05) << updates << " updates over " << truth.size() << " scans";
  EXPECT_LT(max_heading_err, 2.0 * PI / 180);
  EXPECT_GT(updates, 20);
  EXPECT_LT(updates, static_cast<int>(truth.size()) / 2) << "update_min_d / update_min_a gate the updates";
  // The published transform is consistent with the pose: map -> odom -> base_link.
  const Pose2D via_odom = compose(loc.mapToOdom(), odom.back());
  EXPECT_NEAR(via_odom.x, truth.back().x, 0.05);
  EXPECT_NEAR(via_odom.y, truth.back().y, 0.05);
}

TEST(Localizer, TurningOnTheSpotWhileTheBaseDriftsKeepsTheRobot)
{
  // Issue 18: with the slip of a turn in place sampled along each particle's heading only (amcl), a base that slides
  // sideways while it turns is not covered; the estimate lags, then jumps to another fit 0.66-0.76 m away (seed 3;
  // seeds 1-40: max error median 0.16 m, worst 0.76 m). With the slip in a random direction: 0.05 m, worst 0.12 m.
  const OccupancyMap map = room();
  const LocalizerParams params = alandr::localization::realLogParams();
  for (unsigned seed = 1; seed <= 5; ++seed)
  {
    std::mt19937 rng(100 + seed);
    const TurnCase c = turnOnTheSpot(rng, 0.1);
    Localizer loc(map, params, std::mt19937(seed));
    loc.setInitialPose(c.truth[0], Eigen::Vector3d(0.0025, 0.0025, 0.0004).asDiagonal());
    double max_err = 0.0;
    size_t worst_scan = 0;
    std::vector<double> ranges;
    for (size_t i = 0; i < c.truth.size(); ++i)
    {
      const RangeScan scan = noisy(simulate(map, c.truth[i], 0.5 * i), rng, 0.01);
      if (i >= c.turn_begin && i < c.turn_end)
      {
        for (double r : scan.ranges)
        {
          ranges.push_back(std::isfinite(r) ? r : RANGE_MAX);
        }
      }
      const ScanOutcome out = loc.processScan(scan, c.odom[i]);
      ASSERT_EQ(out.status, ScanOutcome::Status::UPDATED) << out.message;
      const double err = std::hypot(out.pose.x - c.truth[i].x, out.pose.y - c.truth[i].y);
      if (err > max_err)
      {
        max_err = err;
        worst_scan = i;
      }
    }
    std::sort(ranges.begin(), ranges.end());
    EXPECT_LT(ranges[ranges.size() / 2], 1.0) << "a narrow place: short ranges while turning, case seed " << seed;
    EXPECT_LT(max_err, 0.3) << "filter seed " << seed << ", scan " << worst_scan << " (turns: scans " << c.turn_begin
                            << "-" << c.turn_end - 1 << ")";
  }
}

/// A drive along corridor() from x = 0.5 at 10 Hz, `step` m per scan; scans for which `odd` is true are seen from
/// `elsewhere` instead (a glitch); the odometry is 2 % long with a little heading noise. With `reverse`, the base backs
/// up for scans [60, 72) while the odometry reports driving on (Freiburg 079 around scan 840).
struct CorridorRun
{
  double max_err = 0.0;
  size_t worst_scan = 0;
  std::vector<size_t> outlier_scans;
};

CorridorRun corridorDrive(const LocalizerParams& params, unsigned seed, int scans, double step, bool reverse,
                          const std::function<bool(size_t)>& odd, const Pose2D& elsewhere)
{
  const OccupancyMap map = corridor();
  std::mt19937 rng(200 + seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Pose2D> truth = {Pose2D(0.5, 1.0, 0.0)}, odom = {Pose2D(2.0, 1.0, -0.3)};
  for (int i = 0; i < scans; ++i)
  {
    const bool back = reverse && i >= 60 && i < 72;
    truth.push_back(compose(truth.back(), Pose2D(back ? -step : step, 0.0, 0.0)));
    odom.push_back(compose(odom.back(), Pose2D(step * 1.02, 0.0, 0.005 * n(rng))));
  }
  Localizer loc(map, params, std::mt19937(seed));
  loc.setInitialPose(truth[0], Eigen::Vector3d(0.0025, 0.0025, 0.0004).asDiagonal());
  CorridorRun run;
  for (size_t i = 0; i < truth.size(); ++i)
  {
    const Pose2D seen = odd(i) ? compose(truth[i], elsewhere) : truth[i];
    const ScanOutcome out = loc.processScan(noisy(simulate(map, seen, 0.1 * i, 180), rng, 0.01), odom[i]);
    EXPECT_EQ(out.status, ScanOutcome::Status::UPDATED) << out.message;
    const double err = std::hypot(out.pose.x - truth[i].x, out.pose.y - truth[i].y);
    if (err > run.max_err)
    {
      run.max_err = err;
      run.worst_scan = i;
    }
    if (out.outlier_scan)
    {
      run.outlier_scans.push_back(i);
    }
  }
  return run;
}

TEST(Localizer, OdometryDrivingOnWhileTheBaseBacksUpIsOvertaken)
{
  // Issue 18, Freiburg 079: for 12 scans the wheels report 0.1 m forward per scan while the base backs up 0.1 m. The
  // odometry model alone cannot reach a pose 2.4 m behind its prediction; the 5 % of outlier particles can.
  const auto none = [](size_t) { return false; };
  LocalizerParams without = alandr::localization::realLogParams();
  without.odom_outlier_fraction = 0.0;
  for (unsigned seed = 1; seed <= 5; ++seed)
  {
    const CorridorRun run = corridorDrive(alandr::localization::realLogParams(), seed, 150, 0.1, true, none, Pose2D());
    EXPECT_LT(run.max_err, 0.4) << "seed " << seed << ", scan " << run.worst_scan;
    EXPECT_TRUE(run.outlier_scans.empty()) << "seed " << seed << ": these scans fit, near the outlier particles";
    EXPECT_GT(corridorDrive(without, seed, 150, 0.1, true, none, Pose2D()).max_err, 1.0)
        << "seed " << seed << ": without outlier particles the estimate follows the odometry";
  }
}

TEST(Localizer, ScansFromElsewhereInADenseDriveAreRiddenThrough)
{
  // Issue 18, dense logs: eight scans (0.8 s at 10 Hz) are seen from 6 m further down the corridor, 0.6 m to the left
  // and turned 0.2 rad (a reference glitch, or a person in front of the laser). Believed, they pull the outlier
  // particles 0.5-0.8 m along; ridden through, the estimate follows the odometry and stays within centimetres.
  const auto glitch = [](size_t i) { return i >= 150 && i < 158; };
  const Pose2D elsewhere(6.0, 0.6, 0.2);
  LocalizerParams believe = alandr::localization::realLogParams();
  believe.laser_outlier_drop = 0.0;
  for (unsigned seed = 1; seed <= 5; ++seed)
  {
    const CorridorRun run =
        corridorDrive(alandr::localization::realLogParams(), seed, 250, 0.05, false, glitch, elsewhere);
    EXPECT_LT(run.max_err, 0.05) << "seed " << seed << ", scan " << run.worst_scan;
    EXPECT_EQ(run.outlier_scans, std::vector<size_t>({150, 151, 152, 153, 154, 155, 156, 157})) << "seed " << seed;
    EXPECT_GT(corridorDrive(believe, seed, 250, 0.05, false, glitch, elsewhere).max_err, 0.3) << "seed " << seed;
  }
  // A run of odd scans longer than laser_outlier_max_scans is believed from then on: the robot may have been carried
  // off, and recovery must see it. The reference fit is learnt anew then; kept, it gated the next scans again (12
  // scans ridden through instead of 10; with sigma_hit 0.1, 24-30 over seeds 1-3).
  const auto carried_off = [](size_t i) { return i >= 150; };
  const CorridorRun run =
      corridorDrive(alandr::localization::realLogParams(), 1, 200, 0.05, false, carried_off, elsewhere);
  const int max_scans = alandr::localization::realLogParams().laser_outlier_max_scans;
  ASSERT_GE(run.outlier_scans.size(), static_cast<size_t>(max_scans));
  EXPECT_EQ(run.outlier_scans.front(), 150u);
  EXPECT_EQ(run.outlier_scans[max_scans - 1], 150u + max_scans - 1);
  EXPECT_EQ(run.outlier_scans.size(), static_cast<size_t>(max_scans))
      << "after the run the scans are believed, not gated again";
}

TEST(Localizer, SparseStepsAreTrackedWithOdometryNoiseOfTheOdometrysSize)
{
  // Issue 18, sparse logs (ACES with every 5th to 11th scan left out: 1.5-2.2 m across a gap): the odometry is right
  // to 2 % here, as the logs' is to 6-7 % (rms along the step; 0.04-0.09 rad of heading per metre). With the former
  // noise (alpha2 = alpha3 = 0.05: 22 % of the step along it and 13 deg of heading per metre, 3-6 times the logs' own
  // error) a 2 m step spreads the 1000 particles over +-0.45 m along and +-26 deg, too thin for a few of them to land
  // where the scan fits: the estimate is 0.17-0.46 m off at its worst (seeds 1-5; 0.13-0.49 m over seeds 1-20; with
  // sigma_hit 0.2 as well, 0.12-0.36 m). With the real-log noise (alpha2 = alpha3 = 0.01, 10 % and 5.7 deg per
  // metre) it is 0.06-0.09 m (0.05-0.10 m over seeds 1-20).
  const auto none = [](size_t) { return false; };
  LocalizerParams wide = alandr::localization::realLogParams();
  wide.odom_alpha2 = 0.05;
  wide.odom_alpha3 = 0.05;
  double wide_worst = 0.0;
  for (unsigned seed = 1; seed <= 5; ++seed)
  {
    const CorridorRun run = corridorDrive(alandr::localization::realLogParams(), seed, 10, 2.0, false, none, Pose2D());
    EXPECT_LT(run.max_err, 0.15) << "seed " << seed << ", scan " << run.worst_scan;
    wide_worst = std::max(wide_worst, corridorDrive(wide, seed, 10, 2.0, false, none, Pose2D()).max_err);
  }
  EXPECT_GT(wide_worst, 0.25) << "with 0.05 the particles are spread too thin for 2 m steps";
}

TEST(Localizer, GatingFollowsOdometryAndNoMotionUpdateForcesAnUpdate)
{
  const OccupancyMap map = room();
  Localizer loc(map, LocalizerParams(), std::mt19937(1));
  const Pose2D truth(1.0, 1.0, 0.3);
  loc.setInitialPose(truth, Eigen::Vector3d(0.01, 0.01, 0.001).asDiagonal());
  const Pose2D odom0(5.0, 5.0, -1.0);
  EXPECT_EQ(loc.processScan(simulate(map, truth, 0.0), odom0).status, ScanOutcome::Status::UPDATED)
      << "the first scan after an initial pose updates without motion";
  const Pose2D step(0.05, 0.0, 0.02);
  const ScanOutcome small = loc.processScan(simulate(map, compose(truth, step), 0.1), compose(odom0, step));
  EXPECT_EQ(small.status, ScanOutcome::Status::NOT_MOVED);
  const Pose2D expected = compose(loc.mapToOdom(), compose(odom0, step));
  EXPECT_NEAR(small.pose.x, expected.x, 1e-12);
  EXPECT_NEAR(small.pose.y, expected.y, 1e-12);
  loc.requestNoMotionUpdate();
  EXPECT_EQ(loc.processScan(simulate(map, compose(truth, step), 0.2), compose(odom0, step)).status,
            ScanOutcome::Status::UPDATED);
  const Pose2D big(0.3, 0.0, 0.0);
  EXPECT_EQ(loc.processScan(simulate(map, compose(truth, big), 0.3), compose(odom0, big)).status,
            ScanOutcome::Status::UPDATED);
}

TEST(Localizer, BadScansAndTimeGoingBackwardsAreHandled)
{
  const OccupancyMap map = room();
  const std::vector<Pose2D> truth = loopPath();
  std::mt19937 rng(3);
  const std::vector<Pose2D> odom = driftingOdometry(truth, rng);
  LocalizerParams params = trackingParams();
  Localizer loc(map, params, std::mt19937(3));
  loc.setInitialPose(truth[0], Eigen::Vector3d(0.01, 0.01, 0.001).asDiagonal());
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int corrupted = 0, rejected = 0, no_beams = 0, jumps = 0;
  double stamp = 100.0;
  for (size_t i = 0; i < truth.size(); ++i)
  {
    RangeScan scan = simulate(map, truth[i], stamp);
    stamp += 0.1;
    // Every scan gets some bad beams; every 7th is broken in one of several ways; every 50th steps back in time.
    for (size_t b = 0; b < scan.ranges.size(); b += 5)
    {
      const double values[] = {std::nan(""),
                               std::numeric_limits<double>::infinity(),
                               -std::numeric_limits<double>::infinity(),
                               -1.0,
                               0.0,
                               0.01,
                               RANGE_MAX,
                               1e9};
      scan.ranges[b] = values[static_cast<size_t>(u(rng) * 8) % 8];
    }
    if (i % 7 == 3)
    {
      ++corrupted;
      switch ((i / 7) % 5)
      {
        case 0:
          scan.ranges.resize(scan.ranges.size() / 2);  // wrong length
          break;
        case 1:
          scan.ranges.assign(scan.ranges.size(), std::nan(""));
          break;
        case 2:
          scan.ranges.clear();
          scan.angles.clear();
          break;
        case 3:
          scan.angles[10] = std::nan("");
          break;
        default:
          scan.range_max = std::nan("");
          break;
      }
    }
    if (i % 50 == 25)
    {
      scan.stamp -= 5.0;  // a looping bag / clock jump
    }
    ScanOutcome out;
    EXPECT_NO_THROW(out = loc.processScan(scan, odom[i]));
    rejected += out.status == ScanOutcome::Status::REJECTED;
    no_beams += out.status == ScanOutcome::Status::NO_VALID_BEAMS;
    jumps += out.time_jump;
    if (i > 50 && out.status != ScanOutcome::Status::REJECTED)
    {
      EXPECT_LT(std::hypot(out.pose.x - truth[i].x, out.pose.y - truth[i].y), 0.1) << "scan " << i;
    }
  }
  EXPECT_GT(corrupted, 50);
  EXPECT_GT(rejected, 0) << "wrong length and bad range limits are rejected";
  EXPECT_GT(jumps, 0);
  // Non-finite odometry is rejected too.
  EXPECT_EQ(loc.processScan(simulate(map, truth[0], stamp), Pose2D(std::nan(""), 0, 0)).status,
            ScanOutcome::Status::REJECTED);
  (void)no_beams;  // all-NaN scans are skipped when they reach the filter (gated ones are not even looked at)
}

TEST(Localizer, GlobalLocalizationConvergesInAnAsymmetricRoom)
{
  const OccupancyMap map = room();
  const std::vector<Pose2D> truth = loopPath();
  std::mt19937 rng(5);
  const std::vector<Pose2D> odom = driftingOdometry(truth, rng);
  LocalizerParams params = trackingParams();
  params.laser_max_beams = 60;
  int converged = 0;
  for (unsigned seed = 1; seed <= 3; ++seed)
  {
    Localizer loc(map, params, std::mt19937(seed));
    loc.globalLocalization();
    EXPECT_EQ(static_cast<int>(loc.particles().size()), params.max_particles);
    ScanOutcome out;
    for (size_t i = 0; i < 600; ++i)
    {
      out = loc.processScan(simulate(map, truth[i], 0.1 * i), odom[i]);
    }
    const double err = std::hypot(out.pose.x - truth[599].x, out.pose.y - truth[599].y);
    converged += err < 0.1;
    EXPECT_LT(static_cast<int>(loc.particles().size()), 1000) << "KLD shrinks the set once localised, seed " << seed;
  }
  EXPECT_GE(converged, 3);
}

TEST(Localizer, SelectiveResamplingWaitsForDegenerateWeights)
{
  const OccupancyMap map = room();
  LocalizerParams params = trackingParams();
  params.resample_min_ess = 0.5;
  Localizer loc(map, params, std::mt19937(4));
  const Pose2D truth(1.0, 1.0, 0.3);
  // A wide initial cloud: the first scan makes the weights degenerate, so it resamples.
  loc.setInitialPose(truth, Eigen::Vector3d(0.25, 0.25, 0.05).asDiagonal());
  EXPECT_TRUE(loc.processScan(simulate(map, truth, 0.0), Pose2D()).resampled);
  // A scan without valid beams is no update and no resampling; a nomotion update of an already resampled, converged
  // cloud keeps many effective particles with a flat model, so it does not resample either.
  RangeScan empty = simulate(map, truth, 0.1);
  empty.ranges.assign(empty.ranges.size(), std::numeric_limits<double>::infinity());
  loc.requestNoMotionUpdate();
  EXPECT_EQ(loc.processScan(empty, Pose2D()).status, ScanOutcome::Status::NO_VALID_BEAMS);
  LocalizerParams flat = params;
  flat.laser_z_hit = 0.0;  // every pose equally likely: the effective sample size stays N
  flat.laser_z_rand = 1.0;
  Localizer uniform(map, flat, std::mt19937(4));
  uniform.setInitialPose(truth, Eigen::Vector3d(0.25, 0.25, 0.05).asDiagonal());
  for (int i = 0; i < 5; ++i)
  {
    uniform.requestNoMotionUpdate();
    const ScanOutcome out = uniform.processScan(simulate(map, truth, 0.2 + i), Pose2D());
    EXPECT_EQ(out.status, ScanOutcome::Status::UPDATED);
    EXPECT_FALSE(out.resampled) << "update " << i;
  }
}

TEST(Localizer, RejectsBadParametersNamingThem)
{
  const OccupancyMap map = room();
  auto expectNamed = [&map](LocalizerParams p, const std::string& name)
  {
    try
    {
      Localizer loc(map, p, std::mt19937(1));
      ADD_FAILURE() << "no error for " << name;
    }
    catch (const std::invalid_argument& e)
    {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  LocalizerParams p;
  p.min_particles = 0;
  expectNamed(p, "min_particles");
  p = LocalizerParams();
  p.max_particles = 10;
  expectNamed(p, "max_particles");
  p = LocalizerParams();
  p.laser_model_type = "beam";
  expectNamed(p, "laser_model_type");
  p = LocalizerParams();
  p.laser_sigma_hit = -1;
  expectNamed(p, "laser_sigma_hit");
  p = LocalizerParams();
  p.resample_interval = 0;
  expectNamed(p, "resample_interval");
  p = LocalizerParams();
  p.odom_alpha3 = -0.1;
  expectNamed(p, "odom_alpha3");
  p = LocalizerParams();
  p.resample_min_ess = 1.5;
  expectNamed(p, "resample_min_ess");
  EXPECT_THROW(Localizer(OccupancyMap(), LocalizerParams(), std::mt19937(1)), std::invalid_argument);
}

TEST(ReferenceMap, RayCastingMarksWallsOccupiedAndTheWayFree)
{
  // A laser at the origin looking along +x at a wall 2 m away, beams -10..+10 deg.
  std::vector<double> ranges, angles;
  for (int i = -10; i <= 10; ++i)
  {
    const double a = i * PI / 180;
    angles.push_back(a);
    ranges.push_back(2.0 / std::cos(a));
  }
  ranges[0] = 81.9;  // a no-return: skipped
  const alandr::localization::PosedScan scan{Pose2D(0, 0, 0), &ranges, &angles};
  alandr::localization::ReferenceMapParams params;
  const OccupancyMap map = alandr::localization::buildReferenceMap({scan}, params);
  int cx, cy;
  map.worldToCell(Eigen::Vector2d(2.02, 0.0), cx, cy);
  EXPECT_EQ(map.at(cx, cy), 100);
  map.worldToCell(Eigen::Vector2d(2.02, 0.3), cx, cy);
  EXPECT_EQ(map.at(cx, cy), 100);
  map.worldToCell(Eigen::Vector2d(1.0, 0.0), cx, cy);
  EXPECT_EQ(map.at(cx, cy), 0);
  map.worldToCell(Eigen::Vector2d(1.0, -0.9), cx, cy);
  ASSERT_TRUE(map.contains(cx, cy));
  EXPECT_EQ(map.at(cx, cy), -1);
  // The map covers the data plus the margin, not the no-return.
  EXPECT_LT(map.width * map.resolution, 2.0 + 2 * params.margin + 0.2);
  EXPECT_THROW(alandr::localization::buildReferenceMap({}, params), std::invalid_argument);
}
