// SPDX-License-Identifier: BSD-3-Clause
// sample_motion_model_odometry: decomposition, and the sample mean and covariance of many draws against the closed
// form. With phi = theta + rot1_hat ~ N(mu, s1^2), trans_hat ~ N(t, st^2), rot2_hat ~ N(rot2, s2^2) independent:
// E[cos phi] = cos(mu) e^(-s1^2/2), E[cos^2 phi] = (1 + cos(2 mu) e^(-2 s1^2)) / 2, E[sin phi cos phi] =
// sin(2 mu) e^(-2 s1^2) / 2, and by Stein's lemma Cov(cos phi, phi) = -s1^2 sin(mu) e^(-s1^2/2).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "alandr/localization/motion_model.h"

namespace
{
using alandr::PI;
using alandr::Pose2D;
using alandr::localization::decomposeOdometry;
using alandr::localization::OdometryIncrement;
using alandr::localization::OdometryMotionModel;
using alandr::localization::OdometryMotionParams;
using alandr::localization::Particle;

struct Moments
{
  Eigen::Vector3d mean;
  Eigen::Matrix3d cov;
};

Moments closedForm(const Pose2D& pose, const OdometryIncrement& inc)
{
  const double mu = pose.theta + inc.rot1;
  const double s1 = inc.sigma_rot1 * inc.sigma_rot1, st = inc.sigma_trans * inc.sigma_trans;
  const double s2 = inc.sigma_rot2 * inc.sigma_rot2;
  const double t = inc.trans, t2 = t * t + st;
  const double ec = std::cos(mu) * std::exp(-s1 / 2), es = std::sin(mu) * std::exp(-s1 / 2);
  const double ecc = (1 + std::cos(2 * mu) * std::exp(-2 * s1)) / 2, ess = 1 - ecc;
  const double esc = std::sin(2 * mu) * std::exp(-2 * s1) / 2;
  Moments m;
  m.mean = Eigen::Vector3d(pose.x + t * ec, pose.y + t * es, pose.theta + inc.rot1 + inc.rot2);
  m.cov << t2 * ecc - t * t * ec * ec, t2 * esc - t * t * ec * es, -t * s1 * es,  //
      t2 * esc - t * t * ec * es, t2 * ess - t * t * es * es, t * s1 * ec,        //
      -t * s1 * es, t * s1 * ec, s1 + s2;
  return m;
}

Moments sampleMoments(const OdometryMotionModel& model, const Pose2D& pose, const Pose2D& prev, const Pose2D& now,
                      int n, std::mt19937& rng)
{
  std::vector<Eigen::Vector3d> samples;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  const double expected_theta = pose.theta + decomposeOdometry(prev, now, model.params()).rot1 +
                                decomposeOdometry(prev, now, model.params()).rot2;
  for (int i = 0; i < n; ++i)
  {
    const Pose2D p = model.sample(pose, prev, now, rng);
    // Unwrap the heading around its expected value so that the moments are those of the unwrapped variable.
    const Eigen::Vector3d v(p.x, p.y, expected_theta + alandr::angleDiff(p.theta, expected_theta));
    samples.push_back(v);
    sum += v;
  }
  Moments m;
  m.mean = sum / n;
  m.cov.setZero();
  for (const Eigen::Vector3d& v : samples)
  {
    m.cov += (v - m.mean) * (v - m.mean).transpose();
  }
  m.cov /= (n - 1);
  return m;
}
}  // namespace

TEST(OdometryMotionModel, DecomposesAsTheBookDoes)
{
  const OdometryIncrement inc = decomposeOdometry(Pose2D(0, 0, 0), Pose2D(1, 1, PI / 2), OdometryMotionParams());
  EXPECT_NEAR(inc.rot1, PI / 4, 1e-12);
  EXPECT_NEAR(inc.trans, std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(inc.rot2, PI / 4, 1e-12);
  // Variances: alpha1 rot1^2 + alpha2 trans^2 etc. with all alphas 0.2.
  EXPECT_NEAR(inc.sigma_rot1, std::sqrt(0.2 * PI * PI / 16 + 0.2 * 2), 1e-12);
  EXPECT_NEAR(inc.sigma_trans, std::sqrt(0.2 * 2 + 0.2 * PI * PI / 16 * 2), 1e-12);
}

TEST(OdometryMotionModel, TurnInPlaceAndBackwardsMoves)
{
  OdometryMotionParams p;
  p.alpha1 = 0.5;
  p.alpha2 = 0.0;
  p.alpha3 = 0.1;
  p.alpha4 = 0.0;
  // A 5 mm drift while turning: no spurious rot1 towards the drift direction.
  OdometryIncrement inc = decomposeOdometry(Pose2D(2, 3, 0.5), Pose2D(2.005, 3.0, 1.5), p);
  EXPECT_DOUBLE_EQ(inc.rot1, 0.0);
  EXPECT_NEAR(inc.rot2, 1.0, 1e-12);
  EXPECT_NEAR(inc.sigma_rot2, std::sqrt(0.5) * 1.0, 1e-12);
  // Straight backwards: rot1 = pi but its noise is measured from the reversed direction, i.e. zero.
  inc = decomposeOdometry(Pose2D(0, 0, 0), Pose2D(-0.5, 0, 0), p);
  EXPECT_NEAR(std::abs(inc.rot1), PI, 1e-12);
  EXPECT_NEAR(inc.sigma_rot1, 0.0, 1e-12);
  EXPECT_NEAR(inc.sigma_rot2, 0.0, 1e-12);
  EXPECT_NEAR(inc.sigma_trans, std::sqrt(0.1) * 0.5, 1e-12);
}

TEST(OdometryMotionModel, NoiseFreeSampleIsTheOdometryIncrementInTheParticleFrame)
{
  OdometryMotionParams zero;
  zero.alpha1 = zero.alpha2 = zero.alpha3 = zero.alpha4 = 0.0;
  const OdometryMotionModel model(zero);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int i = 0; i < 1000; ++i)
  {
    const Pose2D pose(u(rng), u(rng), u(rng)), prev(u(rng), u(rng), u(rng));
    const Pose2D now = compose(prev, Pose2D(0.3 * u(rng), 0.3 * u(rng), 0.5 * u(rng)));
    const Pose2D expected = compose(pose, between(prev, now));
    const Pose2D got = model.sample(pose, prev, now, rng);
    EXPECT_NEAR(got.x, expected.x, 1e-9);
    EXPECT_NEAR(got.y, expected.y, 1e-9);
    EXPECT_NEAR(alandr::angleDiff(got.theta, expected.theta), 0.0, 1e-9);
  }
}

TEST(OdometryMotionModel, SampleMeanAndCovarianceMatchTheClosedForm)
{
  struct Case
  {
    Pose2D pose, prev, now;
    OdometryMotionParams params;
  };
  OdometryMotionParams a;
  a.alpha1 = 0.1;
  a.alpha2 = 0.05;
  a.alpha3 = 0.08;
  a.alpha4 = 0.02;
  OdometryMotionParams b;
  b.alpha1 = 0.4;
  b.alpha2 = 0.3;
  b.alpha3 = 0.2;
  b.alpha4 = 0.1;
  const std::vector<Case> cases = {
      {Pose2D(1, 2, 0.3), Pose2D(0, 0, 0), Pose2D(0.5, 0.2, 0.4), a},
      {Pose2D(-3, 0.5, 2.9), Pose2D(1, 1, -1), Pose2D(1.2, 0.4, -0.2), b},
      {Pose2D(0, 0, -1.5), Pose2D(4, -2, 3.0), Pose2D(4.6, -2.1, -2.9), a},
  };
  std::mt19937 rng(42);
  const int n = 200000;
  for (size_t c = 0; c < cases.size(); ++c)
  {
    const Case& k = cases[c];
    const OdometryMotionModel model(k.params);
    const Moments expected = closedForm(k.pose, decomposeOdometry(k.prev, k.now, k.params));
    const Moments got = sampleMoments(model, k.pose, k.prev, k.now, n, rng);
    for (int i = 0; i < 3; ++i)
    {
      // Mean within 5 standard errors; covariance entries within 5 standard errors of a sample covariance
      // (about sqrt((s_ii s_jj + s_ij^2) / n)), plus a small absolute slack.
      const double se = std::sqrt(expected.cov(i, i) / n);
      EXPECT_NEAR(got.mean(i), expected.mean(i), 5 * se + 1e-9) << "case " << c << " mean " << i;
      for (int j = 0; j < 3; ++j)
      {
        const double se_cov =
            std::sqrt((expected.cov(i, i) * expected.cov(j, j) + expected.cov(i, j) * expected.cov(i, j)) / n);
        EXPECT_NEAR(got.cov(i, j), expected.cov(i, j), 5 * se_cov + 1e-9)
            << "case " << c << " cov(" << i << "," << j << ")\nexpected\n"
            << expected.cov << "\ngot\n"
            << got.cov;
      }
    }
  }
}

TEST(OdometryMotionModel, SampleAllMatchesSampleAndIsReproducible)
{
  const OdometryMotionModel model;
  const Pose2D prev(0, 0, 0), now(0.4, 0.1, 0.3);
  std::vector<Particle> particles(50);
  for (size_t i = 0; i < particles.size(); ++i)
  {
    particles[i].pose = Pose2D(0.1 * i, -0.05 * i, 0.02 * i);
  }
  std::vector<Particle> a = particles, b = particles;
  std::mt19937 rng_a(7), rng_b(7);
  model.sampleAll(a, prev, now, rng_a);
  for (Particle& p : b)
  {
    p.pose = model.sample(p.pose, prev, now, rng_b);
  }
  for (size_t i = 0; i < a.size(); ++i)
  {
    EXPECT_DOUBLE_EQ(a[i].pose.x, b[i].pose.x);
    EXPECT_DOUBLE_EQ(a[i].pose.y, b[i].pose.y);
    EXPECT_DOUBLE_EQ(a[i].pose.theta, b[i].pose.theta);
  }
}

TEST(OdometryMotionModel, OutliersFillADiscAroundTheParticleAtTheirShare)
{
  OdometryMotionParams params;
  params.alpha1 = params.alpha2 = params.alpha3 = params.alpha4 = 0.0;  // the increment itself, exactly
  params.outlier_fraction = 0.1;
  params.outlier_radius_gain = 2.0;
  const OdometryMotionModel model(params);
  const Pose2D prev(0, 0, 0), now(0.3, 0.0, 0.2);  // 0.3 m ahead: outliers within 0.6 m of the start
  std::vector<Particle> particles(20000);
  std::mt19937 rng(3);
  model.sampleAll(particles, prev, now, rng);
  int outliers = 0, behind = 0;
  for (const Particle& p : particles)
  {
    EXPECT_NEAR(p.pose.theta, 0.2, 1e-12) << "every sample turns as the odometry says";
    if (std::hypot(p.pose.x - 0.3, p.pose.y) > 1e-9)
    {
      ++outliers;
      EXPECT_LE(std::hypot(p.pose.x, p.pose.y), 0.6 + 1e-12);
      behind += p.pose.x < 0.0;
    }
  }
  EXPECT_NEAR(outliers / 20000.0, 0.1, 0.01);
  EXPECT_NEAR(behind / static_cast<double>(outliers), 0.5, 0.05) << "as many backwards as forwards";
  // A reported turn in place still gets a disc of OUTLIER_MIN_RADIUS_M.
  std::vector<Particle> turning(2000);
  model.sampleAll(turning, prev, Pose2D(0, 0, 1.0), rng);
  double farthest = 0.0;
  for (const Particle& p : turning)
  {
    farthest = std::max(farthest, std::hypot(p.pose.x, p.pose.y));
  }
  EXPECT_GT(farthest, 0.8 * alandr::localization::OUTLIER_MIN_RADIUS_M);
  EXPECT_LE(farthest, alandr::localization::OUTLIER_MIN_RADIUS_M + 1e-12);
}
