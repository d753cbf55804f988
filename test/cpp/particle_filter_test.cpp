// SPDX-License-Identifier: BSD-3-Clause
// Particle filter pieces: KLD bound, low-variance resampling, recovery averages, clustering, and the filter's
// update/resample steps.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "alandr/localization/clustering.h"
#include "alandr/localization/kld.h"
#include "alandr/localization/particle_filter.h"
#include "alandr/localization/recovery.h"
#include "alandr/localization/resample.h"

namespace
{
using alandr::PI;
using alandr::Pose2D;
using namespace alandr::localization;  // NOLINT: test file

KldParams kldParams(int min_p, int max_p)
{
  KldParams p;
  p.min_particles = min_p;
  p.max_particles = max_p;
  return p;
}
}  // namespace

TEST(Kld, BoundFollowsFoxsFormulaAndStaysWithinMinMax)
{
  KldParams p = kldParams(10, 100000);
  EXPECT_EQ(kldParticleLimit(0, p), 10);
  EXPECT_EQ(kldParticleLimit(1, p), 10);
  // k = 2: (1 / 0.02) * (1 - 2/9 + sqrt(2/9) 0.99)^3 = 96.37 -> 97 (amcl rounds up).
  EXPECT_EQ(kldParticleLimit(2, p), 97);
  // Large k: n ~ (k - 1) / (2 eps) (1 + z sqrt(2 / (9 (k-1))))^3 -> (k-1)/(2 eps) for k -> inf.
  const int k = 1000;
  const double c = 1 - 2.0 / (9 * (k - 1)) + std::sqrt(2.0 / (9 * (k - 1))) * 0.99;
  EXPECT_EQ(kldParticleLimit(k, p), static_cast<int>(std::ceil((k - 1) / 0.02 * c * c * c)));

  for (const KldParams& q : {kldParams(100, 5000), kldParams(500, 2000), kldParams(1, 1)})
  {
    int previous = 0;
    for (int bins = 0; bins <= 20000; bins += 7)
    {
      const int n = kldParticleLimit(bins, q);
      ASSERT_GE(n, q.min_particles) << bins;
      ASSERT_LE(n, q.max_particles) << bins;
      ASSERT_GE(n, previous) << "the bound must not fall as more bins are occupied, at k = " << bins;
      previous = n;
    }
    EXPECT_EQ(kldParticleLimit(20000, q), q.max_particles);
  }
  // A looser error bound needs fewer particles.
  KldParams loose = p;
  loose.kld_err = 0.05;
  EXPECT_LT(kldParticleLimit(50, loose), kldParticleLimit(50, p));
}

TEST(Kld, RejectsInconsistentParameters)
{
  EXPECT_THROW(validate(kldParams(0, 10)), std::invalid_argument);
  EXPECT_THROW(validate(kldParams(100, 10)), std::invalid_argument);
  KldParams p;
  p.kld_err = 0.0;
  EXPECT_THROW(validate(p), std::invalid_argument);
}

TEST(Kld, BinKeysSeparateBinsAndWrapHeading)
{
  const double xy = 0.5, th = 10 * PI / 180;
  EXPECT_EQ(poseBinKey(Pose2D(0.1, 0.1, 0.01), xy, th), poseBinKey(Pose2D(0.4, 0.49, 0.1), xy, th));
  EXPECT_NE(poseBinKey(Pose2D(0.1, 0.1, 0.0), xy, th), poseBinKey(Pose2D(0.6, 0.1, 0.0), xy, th));
  EXPECT_NE(poseBinKey(Pose2D(-0.1, 0.1, 0.0), xy, th), poseBinKey(Pose2D(0.1, 0.1, 0.0), xy, th));
  EXPECT_EQ(poseBinKey(Pose2D(0, 0, PI + 0.01), xy, th), poseBinKey(Pose2D(0, 0, -PI + 0.01), xy, th));
}

TEST(LowVarianceResample, CopiesKeepTheWeightsProportions)
{
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial)
  {
    const int n = 1 + static_cast<int>(rng() % 60);
    const int m = 1 + static_cast<int>(rng() % 2000);
    std::vector<double> w(static_cast<size_t>(n));
    double total = 0.0;
    for (double& x : w)
    {
      x = u(rng) < 0.2 ? 0.0 : std::pow(u(rng), 3);
      total += x;
    }
    if (total == 0.0)
    {
      w[0] = 1.0;
      total = 1.0;
    }
    const std::vector<int> idx = lowVarianceResample(w, m, rng);
    ASSERT_EQ(static_cast<int>(idx.size()), m);
    std::vector<int> copies(static_cast<size_t>(n), 0);
    for (int i : idx)
    {
      ASSERT_GE(i, 0);
      ASSERT_LT(i, n);
      ++copies[static_cast<size_t>(i)];
    }
    for (int i = 0; i < n; ++i)
    {
      const double expected = m * w[static_cast<size_t>(i)] / total;
      // Systematic resampling: floor or ceil of M w_i copies (1e-9 slack for the cumulative sum's rounding).
      EXPECT_GE(copies[i], std::floor(expected - 1e-9)) << "trial " << trial << " particle " << i;
      EXPECT_LE(copies[i], std::ceil(expected + 1e-9)) << "trial " << trial << " particle " << i;
      if (w[static_cast<size_t>(i)] == 0.0)
      {
        EXPECT_EQ(copies[i], 0);
      }
    }
  }
}

TEST(LowVarianceResample, RejectsBadWeights)
{
  std::mt19937 rng(1);
  EXPECT_THROW(lowVarianceResample({}, 3, rng), std::invalid_argument);
  EXPECT_THROW(lowVarianceResample({0.0, 0.0}, 3, rng), std::invalid_argument);
  EXPECT_THROW(lowVarianceResample({1.0, -0.5}, 3, rng), std::invalid_argument);
  EXPECT_THROW(lowVarianceResample({1.0, std::nan("")}, 3, rng), std::invalid_argument);
  EXPECT_THROW(lowVarianceResample({1.0}, -1, rng), std::invalid_argument);
  EXPECT_TRUE(lowVarianceResample({1.0}, 0, rng).empty());
}

TEST(Recovery, RandomFractionFollowsTheSlowAndFastAverages)
{
  RecoveryMonitor off;
  off.update(1.0);
  off.update(0.01);
  EXPECT_EQ(off.randomFraction(), 0.0) << "alphas of 0 disable recovery";

  RecoveryParams p;
  p.alpha_slow = 0.1;
  p.alpha_fast = 0.5;
  RecoveryMonitor m(p);
  for (int i = 0; i < 50; ++i)
  {
    m.update(2.0);
  }
  EXPECT_NEAR(m.randomFraction(), 0.0, 1e-12) << "steady likelihood: no random particles";
  m.update(0.2);  // a sudden drop
  const double w_slow = 2.0 + 0.1 * (0.2 - 2.0), w_fast = 2.0 + 0.5 * (0.2 - 2.0);
  EXPECT_NEAR(m.wSlow(), w_slow, 1e-12);
  EXPECT_NEAR(m.wFast(), w_fast, 1e-12);
  EXPECT_NEAR(m.randomFraction(), 1.0 - w_fast / w_slow, 1e-12);
  m.update(50.0);  // a rise: never a negative fraction
  m.update(50.0);
  EXPECT_EQ(m.randomFraction(), 0.0);
  m.reset();
  EXPECT_EQ(m.randomFraction(), 0.0);
}

TEST(Recovery, DeadBandAndAFrozenReferenceWhileSpread)
{
  RecoveryParams p;
  p.alpha_slow = 0.1;
  p.alpha_fast = 0.5;
  p.min_fraction = 0.5;
  RecoveryMonitor m(p);
  for (int i = 0; i < 50; ++i)
  {
    m.update(1.0);
  }
  m.update(0.7);  // w_fast 0.85, w_slow 0.97: a fraction of 0.12, inside the dead band
  EXPECT_EQ(m.randomFraction(), 0.0) << "w_fast " << m.wFast() << ", w_slow " << m.wSlow();
  // A spread set (global localisation) fits badly: only w_fast follows it, w_slow keeps the localised reference.
  for (int i = 0; i < 10; ++i)
  {
    m.update(0.05, false);
  }
  EXPECT_NEAR(m.wSlow(), 1.0 + 0.1 * (0.7 - 1.0), 1e-12);
  EXPECT_GT(m.randomFraction(), 0.9) << "w_fast " << m.wFast() << ", w_slow " << m.wSlow();
  m.resetFast();
  EXPECT_GT(m.wSlow(), 0.9) << "resetFast keeps w_slow";
  m.update(0.97, false);
  EXPECT_NEAR(m.randomFraction(), 0.0, 1e-12) << "w_fast restarts at the next likelihood";
}

TEST(Clustering, SeparatesModesAndComputesWeightedStatistics)
{
  std::mt19937 rng(42);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Particle> particles;
  for (int i = 0; i < 700; ++i)
  {
    particles.push_back({Pose2D(1.0 + 0.05 * n(rng), 2.0 + 0.08 * n(rng), 0.5 + 0.03 * n(rng)), 1.0});
  }
  for (int i = 0; i < 300; ++i)
  {
    particles.push_back({Pose2D(-4.0 + 0.05 * n(rng), 3.0 + 0.05 * n(rng), -2.0 + 0.03 * n(rng)), 1.0});
  }
  const std::vector<PoseCluster> clusters = clusterParticles(particles, 0.5, 10 * PI / 180);
  ASSERT_EQ(clusters.size(), 2u);
  EXPECT_NEAR(clusters[0].weight, 0.7, 1e-9);
  EXPECT_EQ(clusters[0].count, 700);
  EXPECT_NEAR(clusters[0].mean.x, 1.0, 0.01);
  EXPECT_NEAR(clusters[0].mean.y, 2.0, 0.01);
  EXPECT_NEAR(clusters[0].mean.theta, 0.5, 0.01);
  EXPECT_NEAR(clusters[0].covariance(0, 0), 0.05 * 0.05, 0.3 * 0.05 * 0.05);
  EXPECT_NEAR(clusters[0].covariance(1, 1), 0.08 * 0.08, 0.3 * 0.08 * 0.08);
  EXPECT_NEAR(clusters[0].covariance(2, 2), 0.03 * 0.03, 0.3 * 0.03 * 0.03);
  EXPECT_NEAR(clusters[1].weight, 0.3, 1e-9);
  EXPECT_NEAR(clusters[1].mean.x, -4.0, 0.01);
  // Re-weighting flips the order.
  for (int i = 700; i < 1000; ++i)
  {
    particles[static_cast<size_t>(i)].weight = 5.0;
  }
  EXPECT_NEAR(clusterParticles(particles, 0.5, 10 * PI / 180)[0].mean.x, -4.0, 0.01);
}

TEST(Clustering, HeadingWrapsAroundPi)
{
  std::vector<Particle> particles;
  for (int i = 0; i < 100; ++i)
  {
    const double theta = (i % 2 ? PI - 0.02 : -PI + 0.02);
    particles.push_back({Pose2D(0.2, 0.2, theta), 1.0});
  }
  const std::vector<PoseCluster> clusters = clusterParticles(particles, 0.5, 10 * PI / 180);
  ASSERT_EQ(clusters.size(), 1u);
  EXPECT_NEAR(std::abs(clusters[0].mean.theta), PI, 1e-9);
  EXPECT_NEAR(clusters[0].covariance(2, 2), 0.02 * 0.02, 1e-9);
  EXPECT_TRUE(clusterParticles({}, 0.5, 0.1).empty());
}

TEST(ParticleFilter, UpdateWeightsByLikelihoodWithoutUnderflow)
{
  ParticleFilterParams params;
  params.kld = kldParams(3, 3);
  ParticleFilter pf(params);
  pf.setParticles({{Pose2D(0, 0, 0), 1.0}, {Pose2D(1, 0, 0), 1.0}, {Pose2D(2, 0, 0), 2.0}});
  // Log-likelihoods -10000, -10001, -10002: plain exp() underflows to 0 for all of them.
  pf.update([](const Pose2D& p) { return -10000.0 - p.x; });
  const double a = 1.0, b = std::exp(-1.0), c = 2 * std::exp(-2.0), total = a + b + c;
  EXPECT_NEAR(pf.particles()[0].weight, a / total, 1e-12);
  EXPECT_NEAR(pf.particles()[1].weight, b / total, 1e-12);
  EXPECT_NEAR(pf.particles()[2].weight, c / total, 1e-12);
  // A NaN likelihood everywhere leaves a usable (uniform) set.
  pf.update([](const Pose2D&) { return std::nan(""); });
  for (const Particle& p : pf.particles())
  {
    EXPECT_NEAR(p.weight, 1.0 / 3, 1e-12);
  }
}

TEST(ParticleFilter, ARefusedUpdateLeavesWeightsAndRecoveryAsTheyWere)
{
  ParticleFilterParams params;
  params.kld = kldParams(3, 3);
  params.recovery.alpha_slow = 0.001;
  params.recovery.alpha_fast = 0.1;
  ParticleFilter pf(params);
  pf.setParticles({{Pose2D(0, 0, 0), 1.0}, {Pose2D(1, 0, 0), 1.0}, {Pose2D(2, 0, 0), 2.0}});
  pf.update([](const Pose2D&) { return -1.0; });
  const double w_fast = pf.recovery().wFast();
  double seen = 0.0;
  const SensorUpdateStats stats = pf.update([](const Pose2D& p) { return -5.0 - p.x; }, 1.0, true,
                                            [&seen](double max_ll)
                                            {
                                              seen = max_ll;
                                              return false;
                                            });
  EXPECT_FALSE(stats.accepted);
  EXPECT_DOUBLE_EQ(seen, -5.0) << "the test sees the best particle's log likelihood";
  EXPECT_DOUBLE_EQ(stats.max_log_likelihood, -5.0);
  EXPECT_NEAR(pf.particles()[0].weight, 0.25, 1e-12);
  EXPECT_NEAR(pf.particles()[2].weight, 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(pf.recovery().wFast(), w_fast);
  EXPECT_TRUE(pf.update([](const Pose2D&) { return -1.0; }, 1.0, true, [](double) { return true; }).accepted);
}

TEST(ParticleFilter, KldResamplingAdaptsTheParticleCount)
{
  ParticleFilterParams params;
  params.kld = kldParams(100, 5000);
  ParticleFilter pf(params);
  std::mt19937 rng(42);
  // Concentrated: everything in one bin -> min_particles.
  pf.initGaussian(Pose2D(0.25, 0.25, 0.05), Eigen::Vector3d(1e-4, 1e-4, 1e-5).asDiagonal(), rng);
  EXPECT_EQ(static_cast<int>(pf.particles().size()), 5000);
  pf.resample(rng, ParticleFilter::PoseSampler());
  EXPECT_EQ(static_cast<int>(pf.particles().size()), 100);
  double total = 0.0;
  for (const Particle& p : pf.particles())
  {
    total += p.weight;
    EXPECT_NEAR(p.pose.x, 0.25, 0.1);
  }
  EXPECT_NEAR(total, 1.0, 1e-9);
  // Spread over 20 m x 20 m x 2 pi: thousands of bins -> max_particles.
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  pf.initFromSampler([&u](std::mt19937& r) { return Pose2D(u(r), u(r), 0.3 * u(r)); }, 5000, rng);
  pf.resample(rng, ParticleFilter::PoseSampler());
  EXPECT_EQ(static_cast<int>(pf.particles().size()), 5000);
  // In between: about 2 x 2 x 1 bins.
  pf.initGaussian(Pose2D(0, 0, 0.05), Eigen::Vector3d(0.04, 0.04, 1e-5).asDiagonal(), rng);
  pf.resample(rng, ParticleFilter::PoseSampler());
  EXPECT_GT(static_cast<int>(pf.particles().size()), 100);
  EXPECT_LT(static_cast<int>(pf.particles().size()), 5000);
}

TEST(ParticleFilter, ResamplingFollowsTheWeights)
{
  ParticleFilterParams params;
  params.kld = kldParams(1000, 1000);
  ParticleFilter pf(params);
  std::mt19937 rng(42);
  pf.setParticles({{Pose2D(0, 0, 0), 0.75}, {Pose2D(5, 0, 0), 0.25}, {Pose2D(9, 0, 0), 0.0}});
  pf.resample(rng, ParticleFilter::PoseSampler());
  int at0 = 0, at5 = 0, at9 = 0;
  for (const Particle& p : pf.particles())
  {
    at0 += p.pose.x == 0.0;
    at5 += p.pose.x == 5.0;
    at9 += p.pose.x == 9.0;
  }
  EXPECT_EQ(at0, 750);
  EXPECT_EQ(at5, 250);
  EXPECT_EQ(at9, 0);
}

TEST(ParticleFilter, RecoveryInjectsRandomParticlesAfterALikelihoodDrop)
{
  ParticleFilterParams params;
  params.kld = kldParams(500, 500);
  params.recovery.alpha_slow = 0.001;
  params.recovery.alpha_fast = 0.1;
  ParticleFilter pf(params);
  std::mt19937 rng(42);
  pf.initGaussian(Pose2D(0, 0, 0), Eigen::Matrix3d::Identity() * 1e-4, rng);
  const ParticleFilter::PoseSampler far = [](std::mt19937&) { return Pose2D(100, 100, 0); };
  for (int i = 0; i < 20; ++i)
  {
    pf.update([](const Pose2D&) { return std::log(0.5); });
    EXPECT_EQ(pf.resample(rng, far), 0) << "steady likelihood, update " << i;
  }
  for (int i = 0; i < 5; ++i)
  {
    pf.update([](const Pose2D&) { return std::log(0.005); });
  }
  const double fraction = pf.recovery().randomFraction();
  EXPECT_GT(fraction, 0.3);
  const int injected = pf.resample(rng, far);
  EXPECT_NEAR(injected, 500 * fraction, 5 * std::sqrt(500 * fraction * (1 - fraction)));
  EXPECT_NEAR(pf.recovery().randomFraction(), fraction, 1e-12)
      << "unlike amcl, the averages persist after an injection (Prob. Robotics Table 8.3), so that the filter keeps "
         "injecting while the likelihood stays low";
}
