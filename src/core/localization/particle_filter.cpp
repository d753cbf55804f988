// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/localization/particle_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "alandr/localization/bin_table.h"
#include "alandr/localization/resample.h"

namespace alandr
{
namespace localization
{
ParticleFilter::ParticleFilter(const ParticleFilterParams& params) : params_(params), recovery_(params.recovery)
{
  validate(params.kld);
}

void ParticleFilter::initGaussian(const Pose2D& mean, const Eigen::Matrix3d& cov, std::mt19937& rng)
{
  // x = mean + V sqrt(L) n with cov = V L V^T: works for singular (e.g. zero) covariances, unlike a Cholesky factor.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(0.5 * (cov + cov.transpose()));
  const Eigen::Matrix3d a = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
  std::normal_distribution<double> unit(0.0, 1.0);
  const int n = params_.kld.max_particles;
  particles_.assign(static_cast<size_t>(n), Particle());
  for (Particle& p : particles_)
  {
    const Eigen::Vector3d d = a * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    p.pose = Pose2D(mean.x + d.x(), mean.y + d.y(), normalizeAngle(mean.theta + d.z()));
    p.weight = 1.0 / n;
  }
  recovery_.reset();
}

void ParticleFilter::initFromSampler(const PoseSampler& sampler, int count, std::mt19937& rng)
{
  if (count < 1)
  {
    throw std::invalid_argument("initFromSampler: count must be >= 1");
  }
  particles_.assign(static_cast<size_t>(count), Particle());
  for (Particle& p : particles_)
  {
    p.pose = sampler(rng);
    p.weight = 1.0 / count;
  }
  recovery_.resetFast();
}

void ParticleFilter::setParticles(std::vector<Particle> particles)
{
  double total = 0.0;
  for (const Particle& p : particles)
  {
    total += p.weight;
  }
  if (particles.empty() || !(total > 0.0) || !std::isfinite(total))
  {
    throw std::invalid_argument("setParticles: empty set or weights not summing to a positive number");
  }
  for (Particle& p : particles)
  {
    p.weight /= total;
  }
  particles_ = std::move(particles);
}

void ParticleFilter::predict(const MotionModel& model, const Pose2D& odom_prev, const Pose2D& odom_now,
                             std::mt19937& rng)
{
  model.sampleAll(particles_, odom_prev, odom_now, rng);
}

SensorUpdateStats ParticleFilter::update(const LogLikelihood& log_likelihood, double recovery_exponent, bool learn_slow,
                                         const AcceptTest& accept)
{
  SensorUpdateStats stats;
  const size_t n = particles_.size();
  if (n == 0)
  {
    return stats;
  }
  log_scratch_.resize(n);
  double max_ll = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < n; ++i)
  {
    log_scratch_[i] = log_likelihood(particles_[i].pose);
    max_ll = std::max(max_ll, log_scratch_[i]);
  }
  stats.max_log_likelihood = max_ll;
  if (accept && !accept(max_ll))
  {
    stats.accepted = false;
    return stats;
  }
  double max_log_weight = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < n; ++i)
  {
    const double lw = std::log(particles_[i].weight) + log_scratch_[i];
    particles_[i].weight = lw;  // temporarily the log weight
    max_log_weight = std::max(max_log_weight, lw);
  }
  double total = 0.0;
  if (std::isfinite(max_log_weight))
  {
    // Log-sum-exp: the best particle gets exp(0) = 1, so the sum cannot underflow.
    for (Particle& p : particles_)
    {
      p.weight = std::isnan(p.weight) ? 0.0 : std::exp(p.weight - max_log_weight);
      total += p.weight;
    }
  }
  if (!(total > 0.0) || !std::isfinite(total))
  {
    for (Particle& p : particles_)
    {
      p.weight = 1.0;
    }
    total = static_cast<double>(n);
  }
  double sum_sq = 0.0;
  for (Particle& p : particles_)
  {
    p.weight /= total;
    sum_sq += p.weight * p.weight;
  }
  double w_avg = 0.0;
  for (size_t i = 0; i < n; ++i)
  {
    const double v = std::exp(recovery_exponent * log_scratch_[i]);
    w_avg += std::isfinite(v) ? v : 0.0;
  }
  w_avg /= static_cast<double>(n);
  recovery_.update(w_avg, learn_slow);
  stats.w_avg = w_avg;
  stats.effective_sample_size = sum_sq > 0.0 ? 1.0 / sum_sq : 0.0;
  return stats;
}

int ParticleFilter::resample(std::mt19937& rng, const PoseSampler& random_pose)
{
  if (particles_.empty())
  {
    return 0;
  }
  const KldParams& kld = params_.kld;
  const double w_diff = random_pose ? recovery_.randomFraction() : 0.0;
  std::vector<double> weights(particles_.size());
  for (size_t i = 0; i < particles_.size(); ++i)
  {
    weights[i] = particles_[i].weight;
  }
  // A systematic sample of the largest size, in random order: any prefix is then an (exchangeable) sample of the
  // weighted set, which KLD-sampling can cut where its bound is met.
  std::vector<int> draws = lowVarianceResample(weights, kld.max_particles, rng);
  std::shuffle(draws.begin(), draws.end(), rng);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<Particle> next;
  next.reserve(draws.size());
  BinTable bins(draws.size());
  int random_count = 0;
  int limit = kldParticleLimit(0, kld);
  size_t limit_bins = 0;
  for (int index : draws)
  {
    Particle p;
    if (w_diff > 0.0 && uniform(rng) < w_diff)
    {
      p.pose = random_pose(rng);
      ++random_count;
    }
    else
    {
      p.pose = particles_[static_cast<size_t>(index)].pose;
    }
    bins.insert(poseBinKey(p.pose, kld.bin_size_xy, kld.bin_size_theta), 0);
    next.push_back(p);
    if (bins.size() != limit_bins)  // the bound changes only with the number of occupied bins
    {
      limit_bins = bins.size();
      limit = kldParticleLimit(static_cast<int>(limit_bins), kld);
    }
    if (static_cast<int>(next.size()) >= limit)
    {
      break;
    }
  }
  const double w = 1.0 / static_cast<double>(next.size());
  for (Particle& p : next)
  {
    p.weight = w;
  }
  particles_ = std::move(next);
  return random_count;
}

std::vector<PoseCluster> ParticleFilter::clusters() const
{
  return clusterParticles(particles_, params_.kld.bin_size_xy, params_.kld.bin_size_theta);
}
}  // namespace localization
}  // namespace alandr
