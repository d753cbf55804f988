// SPDX-License-Identifier: BSD-3-Clause
// Trajectory metrics on synthetic trajectories: alignment and scale recover known ones, RPE and the lost rule.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "alandr/eval/trajectory_metrics.h"

using alandr::Pose2D;
using alandr::eval::evaluateTrajectory;

namespace
{
std::vector<Pose2D> squareRoute(int n)
{
  std::vector<Pose2D> out;
  for (int i = 0; i < n; ++i)
  {
    const double t = 0.1 * i;
    out.emplace_back(3.0 * std::cos(t * 0.3), 2.0 * std::sin(t * 0.3),
                     alandr::normalizeAngle(t * 0.3 + alandr::PI / 2));
  }
  return out;
}
}  // namespace

TEST(Metrics, RigidlyMovedCopyHasZeroAlignedError)
{
  const auto ref = squareRoute(300);
  const Pose2D T(5.0, -2.0, 0.7);
  std::vector<Pose2D> est;
  for (const auto& p : ref)
  {
    est.push_back(compose(alandr::inverse(T), p));
  }
  const auto m = evaluateTrajectory(est, ref);
  EXPECT_NEAR(m.ate_rmse_m, 0.0, 1e-9);
  EXPECT_GT(m.ate_unaligned_rmse_m, 1.0);
  EXPECT_NEAR(m.alignment.x, T.x, 1e-9);
  EXPECT_NEAR(m.alignment.y, T.y, 1e-9);
  EXPECT_NEAR(m.alignment.theta, T.theta, 1e-9);
  EXPECT_NEAR(m.rpe_trans_mean_m, 0.0, 1e-9);
  EXPECT_NEAR(m.rpe_rot_mean_deg, 0.0, 1e-9);
  EXPECT_GT(m.rpe_pairs, 100);
  EXPECT_FALSE(m.lost);
}

TEST(Metrics, ConstantOffsetGivesItsNormAsUnalignedAte)
{
  const auto ref = squareRoute(200);
  std::vector<Pose2D> est;
  for (const auto& p : ref)
  {
    est.emplace_back(p.x + 0.3, p.y - 0.4, p.theta);
  }
  const auto m = evaluateTrajectory(est, ref);
  EXPECT_NEAR(m.ate_unaligned_rmse_m, 0.5, 1e-9);
  EXPECT_NEAR(m.ate_rmse_m, 0.0, 1e-9);
}

TEST(Metrics, RpeOfAHeadingDriftMatchesTheDriftOverOneMetre)
{
  // Straight line, 0.06 m steps; the estimate turns 0.01 rad more per step: pairs are 17 steps (1.02 m) apart.
  std::vector<Pose2D> ref, est;
  Pose2D e;
  for (int i = 0; i < 200; ++i)
  {
    ref.emplace_back(0.06 * i, 0.0, 0.0);
    est.push_back(e);
    e = compose(e, Pose2D(0.06, 0.0, 0.01));
  }
  const auto m = evaluateTrajectory(est, ref);
  EXPECT_NEAR(m.rpe_rot_mean_deg, alandr::rad2deg(0.17), 1e-6);
  EXPECT_GT(m.rpe_trans_mean_m, 0.0);
  EXPECT_FALSE(m.lost) << "0.01 rad per step is far below 10 deg";
}

TEST(Metrics, LostWhenMoreThanTwoPercentOfStepsJump)
{
  const auto ref = squareRoute(500);
  std::vector<Pose2D> est = ref;
  std::mt19937 rng(42);
  // 3 % of consecutive pairs get a 0.5 m jump in the estimate (applied to every later pose so only one pair breaks).
  std::uniform_int_distribution<int> pick(1, 498);
  std::set<int> jump_set;
  while (jump_set.size() < 15)
  {
    jump_set.insert(pick(rng));
  }
  const std::vector<int> jumps(jump_set.begin(), jump_set.end());
  for (int k : jumps)
  {
    for (size_t i = static_cast<size_t>(k); i < est.size(); ++i)
    {
      est[i].x += 0.5;
    }
  }
  const auto m = evaluateTrajectory(est, ref);
  EXPECT_TRUE(m.lost) << "off fraction " << m.off_fraction;
  // 5 jumps = 1 %: not lost.
  est = ref;
  for (size_t j = 0; j < 5; ++j)
  {
    for (size_t i = static_cast<size_t>(jumps[j]); i < est.size(); ++i)
    {
      est[i].y += 0.5;
    }
  }
  EXPECT_FALSE(evaluateTrajectory(est, ref).lost);
}

TEST(Metrics, ScaleIsTheEstimatesSizeAgainstTheReferences)
{
  const auto ref = squareRoute(300);
  EXPECT_NEAR(evaluateTrajectory(ref, ref).estimate_scale, 1.0, 1e-12);
  // Drawn 0.3 % too large about an arbitrary point, then turned and moved: the rigid ATE sees the size, the scale
  // names it.
  const Pose2D T(5.0, -2.0, 0.7);
  std::vector<Pose2D> est;
  for (const auto& p : ref)
  {
    est.push_back(compose(T, Pose2D(1.0 + 1.003 * (p.x - 1.0), -2.0 + 1.003 * (p.y + 2.0), p.theta)));
  }
  const auto m = evaluateTrajectory(est, ref);
  EXPECT_NEAR(m.estimate_scale, 1.003, 1e-9);
  EXPECT_GT(m.ate_rmse_m, 0.002);
  EXPECT_TRUE(std::isnan(evaluateTrajectory(squareRoute(1), squareRoute(1)).estimate_scale));
}

TEST(Metrics, SizeMismatchThrows)
{
  EXPECT_THROW(evaluateTrajectory(squareRoute(3), squareRoute(4)), std::invalid_argument);
}

TEST(Pose2D, ComposeInverseExamples)
{
  const Pose2D a(1.0, 0.0, alandr::PI / 2);
  const Pose2D c = compose(a, Pose2D(1.0, 0.0, 0.0));
  EXPECT_NEAR(c.x, 1.0, 1e-12);
  EXPECT_NEAR(c.y, 1.0, 1e-12);
  const Pose2D ai = alandr::inverse(a);
  EXPECT_NEAR(ai.x, 0.0, 1e-12);
  EXPECT_NEAR(ai.y, 1.0, 1e-12);
  EXPECT_NEAR(ai.theta, -alandr::PI / 2, 1e-12);
  EXPECT_NEAR(alandr::normalizeAngle(3 * alandr::PI / 2), -alandr::PI / 2, 1e-12);
  EXPECT_NEAR(alandr::normalizeAngle(alandr::PI), alandr::PI, 1e-12);
}
