// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/localization/localizer.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace alandr
{
namespace localization
{
namespace
{
/// m: the filter counts as localised while its particles' position spread (the root of the trace of their position
/// covariance) is below this, the size of a KLD / cluster bin.
constexpr double CONVERGED_SPREAD_M = 0.5;
/// Roughening std during annealing, as a fraction of laser_sigma_hit (position) and, for the heading, divided by a
/// typical beam length (a heading error of d / lever moves the endpoints at that range by d).
constexpr double ROUGHENING_FRACTION = 0.5;
constexpr double ROUGHENING_LEVER_M = 2.0;
/// The reference fit of the outlier-scan test follows the accepted scans with this gain (as recovery_alpha_fast).
constexpr double REFERENCE_FIT_ALPHA = 0.1;

void require(bool ok, const std::string& name, double value, const std::string& rule)
{
  if (!ok)
  {
    std::ostringstream ss;
    ss << name << " must be " << rule << ", got " << value;
    throw std::invalid_argument(ss.str());
  }
}

bool finitePose(const Pose2D& p)
{
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta);
}

ParticleFilterParams filterParams(const LocalizerParams& p)
{
  ParticleFilterParams f;
  f.kld.min_particles = p.min_particles;
  f.kld.max_particles = p.max_particles;
  f.kld.kld_err = p.kld_err;
  f.kld.kld_z = p.kld_z;
  f.recovery.alpha_slow = p.recovery_alpha_slow;
  f.recovery.alpha_fast = p.recovery_alpha_fast;
  f.recovery.min_fraction = p.recovery_min_fraction;
  return f;
}

const LocalizerParams& checked(const LocalizerParams& p);

OdometryMotionParams motionParams(const LocalizerParams& p)
{
  OdometryMotionParams m;
  m.alpha1 = p.odom_alpha1;
  m.alpha2 = p.odom_alpha2;
  m.alpha3 = p.odom_alpha3;
  m.alpha4 = p.odom_alpha4;
  m.outlier_fraction = p.odom_outlier_fraction;
  m.outlier_radius_gain = p.odom_outlier_radius_gain;
  return m;
}
const LocalizerParams& checked(const LocalizerParams& p)
{
  validate(p);
  return p;
}
}  // namespace

void validate(const LocalizerParams& p)
{
  require(p.min_particles >= 1, "min_particles", p.min_particles, ">= 1");
  require(p.max_particles >= p.min_particles, "max_particles", p.max_particles, ">= min_particles");
  require(p.kld_err > 0.0, "kld_err", p.kld_err, "> 0");
  require(std::isfinite(p.kld_z), "kld_z", p.kld_z, "finite");
  require(p.update_min_d >= 0.0, "update_min_d", p.update_min_d, ">= 0");
  require(p.update_min_a >= 0.0, "update_min_a", p.update_min_a, ">= 0");
  require(p.resample_interval >= 1, "resample_interval", p.resample_interval, ">= 1");
  require(p.resample_min_ess >= 0.0 && p.resample_min_ess <= 1.0, "resample_min_ess", p.resample_min_ess, "in [0, 1]");
  require(p.recovery_alpha_slow >= 0.0 && p.recovery_alpha_slow <= 1.0, "recovery_alpha_slow", p.recovery_alpha_slow,
          "in [0, 1]");
  require(p.recovery_alpha_fast >= 0.0 && p.recovery_alpha_fast <= 1.0, "recovery_alpha_fast", p.recovery_alpha_fast,
          "in [0, 1]");
  require(p.recovery_min_fraction >= 0.0 && p.recovery_min_fraction < 1.0, "recovery_min_fraction",
          p.recovery_min_fraction, "in [0, 1)");
  parseLaserModelType(p.laser_model_type);
  require(p.laser_max_beams >= 2, "laser_max_beams", p.laser_max_beams, ">= 2");
  require(p.laser_z_hit >= 0.0, "laser_z_hit", p.laser_z_hit, ">= 0");
  require(p.laser_z_rand >= 0.0, "laser_z_rand", p.laser_z_rand, ">= 0");
  require(p.laser_z_hit + p.laser_z_rand > 0.0, "laser_z_hit + laser_z_rand", p.laser_z_hit + p.laser_z_rand, "> 0");
  require(p.laser_sigma_hit > 0.0, "laser_sigma_hit", p.laser_sigma_hit, "> 0");
  require(p.laser_likelihood_max_dist > 0.0, "laser_likelihood_max_dist", p.laser_likelihood_max_dist, "> 0");
  require(std::isfinite(p.laser_sigma_hit_max), "laser_sigma_hit_max", p.laser_sigma_hit_max, "finite");
  require(p.laser_outlier_drop >= 0.0, "laser_outlier_drop", p.laser_outlier_drop, ">= 0");
  require(p.laser_outlier_max_scans >= 0, "laser_outlier_max_scans", p.laser_outlier_max_scans, ">= 0");
  require(p.laser_max_range <= 0.0 || p.laser_max_range > std::max(0.0, p.laser_min_range), "laser_max_range",
          p.laser_max_range, "<= 0 (use the scan's) or above laser_min_range");
  require(p.odom_alpha1 >= 0.0, "odom_alpha1", p.odom_alpha1, ">= 0");
  require(p.odom_alpha2 >= 0.0, "odom_alpha2", p.odom_alpha2, ">= 0");
  require(p.odom_alpha3 >= 0.0, "odom_alpha3", p.odom_alpha3, ">= 0");
  require(p.odom_alpha4 >= 0.0, "odom_alpha4", p.odom_alpha4, ">= 0");
  require(p.odom_outlier_fraction >= 0.0 && p.odom_outlier_fraction <= 1.0, "odom_outlier_fraction",
          p.odom_outlier_fraction, "in [0, 1]");
  require(p.odom_outlier_radius_gain >= 0.0, "odom_outlier_radius_gain", p.odom_outlier_radius_gain, ">= 0");
}

Localizer::Localizer(const maps::OccupancyMap& map, const LocalizerParams& params, std::mt19937 rng)
    : params_(checked(params)),
      map_(map),
      rng_(std::move(rng)),
      motion_(motionParams(params)),
      filter_(filterParams(params)),
      model_type_(LaserModelType::LIKELIHOOD_FIELD)
{
  model_type_ = parseLaserModelType(params.laser_model_type);
  if (map.width <= 0 || map.height <= 0 || map.data.size() != static_cast<size_t>(map.width) * map.height ||
      !(map.resolution > 0.0))
  {
    throw std::invalid_argument("localizer: empty or inconsistent map");
  }
  for (size_t i = 0; i < map.data.size(); ++i)
  {
    if (map.data[i] == maps::CELL_FREE)
    {
      free_cells_.push_back(static_cast<int>(i));
    }
  }
  if (params.laser_max_range > 0.0)
  {
    ensureField(params.laser_max_range);
  }
  setInitialPose(Pose2D(), Eigen::Matrix3d::Zero());
}

Localizer::~Localizer() = default;

void Localizer::ensureField(double max_range)
{
  if (field_ && field_->params().max_range == max_range)
  {
    return;
  }
  LikelihoodFieldParams lp;
  lp.type = model_type_;
  lp.z_hit = params_.laser_z_hit;
  lp.z_rand = params_.laser_z_rand;
  lp.sigma_hit = params_.laser_sigma_hit;
  lp.max_dist = params_.laser_likelihood_max_dist;
  lp.max_range = max_range;
  lp.interpolate = params_.laser_likelihood_interpolate;
  field_ = std::make_unique<LikelihoodField>(map_, lp);
}

void Localizer::setLaserPose(const Pose2D& laser_in_base)
{
  laser_in_base_ = laser_in_base;
}

void Localizer::setInitialPose(const Pose2D& pose, const Eigen::Matrix3d& cov)
{
  filter_.initGaussian(pose, cov, rng_);
  pose_ = pose;
  covariance_ = cov;
  have_odom_ = false;  // the next scan's odometry is the reference of this pose
  force_update_ = true;
  updates_since_resample_ = 0;
  have_reference_fit_ = false;
  outlier_run_ = 0;
}

void Localizer::globalLocalization()
{
  filter_.initFromSampler([this](std::mt19937& rng) { return randomFreePose(rng); }, params_.max_particles, rng_);
  have_odom_ = false;
  force_update_ = true;
  updates_since_resample_ = 0;
  have_reference_fit_ = false;
  outlier_run_ = 0;
}

void Localizer::requestNoMotionUpdate()
{
  force_update_ = true;
}

Pose2D Localizer::randomFreePose(std::mt19937& rng) const
{
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double cx, cy;
  if (free_cells_.empty())
  {
    cx = unit(rng) * map_.width;
    cy = unit(rng) * map_.height;
  }
  else
  {
    const int cell = free_cells_[std::uniform_int_distribution<size_t>(0, free_cells_.size() - 1)(rng)];
    cx = cell % map_.width + unit(rng);
    cy = cell / map_.width + unit(rng);
  }
  const Eigen::Vector2d p = transformPoint(map_.origin, Eigen::Vector2d(cx * map_.resolution, cy * map_.resolution));
  return Pose2D(p.x(), p.y(), normalizeAngle(-PI + 2.0 * PI * unit(rng)));
}

void Localizer::roughen(double sigma)
{
  // Roughening (Gordon et al. 1993) while annealing: the resampled copies are diffused on the scale of the sensor
  // model's sigma, so that the set keeps exploring the inside of its modes while the likelihood is sharpened, instead
  // of settling a few centimetres off around whichever copies happened to be drawn (the motion model alone barely
  // moves particles sideways).
  std::normal_distribution<double> xy(0.0, ROUGHENING_FRACTION * sigma);
  std::normal_distribution<double> yaw(0.0, ROUGHENING_FRACTION * sigma / ROUGHENING_LEVER_M);
  std::vector<Particle> set = filter_.particles();
  for (Particle& p : set)
  {
    p.pose = Pose2D(p.pose.x + xy(rng_), p.pose.y + xy(rng_), normalizeAngle(p.pose.theta + yaw(rng_)));
  }
  filter_.setParticles(std::move(set));
}

void Localizer::estimate()
{
  const std::vector<PoseCluster> clusters = filter_.clusters();
  if (clusters.empty())
  {
    return;
  }
  pose_ = clusters.front().mean;
  covariance_ = clusters.front().covariance;
}

ScanOutcome Localizer::processScan(const RangeScan& scan, const Pose2D& odom_pose)
{
  ScanOutcome out;
  out.pose = pose_;
  out.covariance = covariance_;
  out.particles = static_cast<int>(filter_.particles().size());
  if (!acceptInput(scan, odom_pose, out))
  {
    return out;
  }
  const Pose2D delta = between(last_update_odom_, odom_pose);
  const bool moved = translationNorm(delta) > params_.update_min_d || std::abs(delta.theta) > params_.update_min_a;
  if (!moved && !force_update_)
  {
    out.status = ScanOutcome::Status::NOT_MOVED;
    out.pose = compose(map_to_odom_, odom_pose);
    return out;
  }
  double max_range = 0.0;
  if (!selectBeams(scan, max_range, out))
  {
    return out;
  }
  if (endpoints_.empty())
  {
    out.status = ScanOutcome::Status::NO_VALID_BEAMS;
    out.message = "no valid beam in the scan";
    out.pose = compose(map_to_odom_, odom_pose);
    return out;
  }
  ensureField(max_range);

  if (moved)
  {
    filter_.predict(motion_, last_update_odom_, odom_pose, rng_);
  }
  last_update_odom_ = odom_pose;
  const LikelihoodField& field = *field_;
  const double scale = annealingScale();
  out.likelihood_scale = scale;
  // The recovery monitor sees the unscaled per-beam likelihood, so that annealing does not fake a likelihood drop.
  const double recovery_exponent = model_type_ == LaserModelType::LIKELIHOOD_FIELD_PROB
                                       ? 1.0 / (scale * static_cast<double>(endpoints_.size()))
                                       : 1.0;
  // w_slow is the reference likelihood of a localised filter: it learns only while the set is compact, not from a set
  // spread over several hypotheses (global localisation, recovery), whose low average would make any wrong mode it
  // then settles on look good.
  const auto log_weight = [&field, scale, this](const Pose2D& pose)
  { return scale * field.scanLogWeight(pose, endpoints_); };
  const double per_beam = 1.0 / (scale * static_cast<double>(endpoints_.size()));
  const SensorUpdateStats stats = filter_.update(log_weight, recovery_exponent, converged_,
                                                 [this, per_beam, &out](double max_ll)
                                                 {
                                                   out.best_fit = max_ll * per_beam;
                                                   out.reference_fit = have_reference_fit_ ? reference_fit_ : 0.0;
                                                   return acceptFit(out.best_fit);
                                                 });
  out.outlier_scan = !stats.accepted;
  out.w_slow = filter_.recovery().wSlow();
  out.w_fast = filter_.recovery().wFast();
  estimate();
  map_to_odom_ = compose(pose_, inverse(odom_pose));
  force_update_ = false;
  if (stats.accepted)
  {
    resampleIfDue(stats, scale, out);
  }
  out.status = ScanOutcome::Status::UPDATED;
  out.pose = pose_;
  out.covariance = covariance_;
  out.particles = static_cast<int>(filter_.particles().size());
  return out;
}

bool Localizer::acceptInput(const RangeScan& scan, const Pose2D& odom_pose, ScanOutcome& out)
{
  if (scan.ranges.size() != scan.angles.size())
  {
    out.message = "scan has " + std::to_string(scan.ranges.size()) + " ranges but " +
                  std::to_string(scan.angles.size()) + " angles";
    return false;
  }
  if (!finitePose(odom_pose) || !std::isfinite(scan.stamp))
  {
    out.message = "non-finite odometry pose or stamp";
    return false;
  }
  if (have_stamp_ && scan.stamp < last_stamp_)
  {
    // Logged clocks jitter and bags loop. The odometry pose, not the clock, carries the motion: a looping bag's
    // odometry jumps back with the robot, and that jump is applied (with its large noise) like any other motion.
    std::ostringstream ss;
    ss << "time went backwards by " << (last_stamp_ - scan.stamp) << " s";
    out.message = ss.str();
    out.time_jump = true;
  }
  last_stamp_ = scan.stamp;
  have_stamp_ = true;
  if (!have_odom_)
  {
    last_update_odom_ = odom_pose;
    have_odom_ = true;
    force_update_ = true;
  }
  return true;
}

bool Localizer::selectBeams(const RangeScan& scan, double& max_range, ScanOutcome& out)
{
  const double min_range = params_.laser_min_range > 0.0 ? params_.laser_min_range : scan.range_min;
  max_range = params_.laser_max_range > 0.0 ? params_.laser_max_range : scan.range_max;
  if (!(max_range > 0.0) || !std::isfinite(max_range) || !(max_range > min_range))
  {
    out.message =
        "unusable range limits: range_min " + std::to_string(min_range) + ", range_max " + std::to_string(max_range);
    return false;
  }
  // amcl's beam subsample: every step-th beam so that about laser_max_beams are tried.
  const size_t n = scan.ranges.size();
  const size_t step = std::max<size_t>(1, n > 1 ? (n - 1) / static_cast<size_t>(params_.laser_max_beams - 1) : 1);
  endpoints_.clear();
  for (size_t i = 0; i < n; i += step)
  {
    const double r = scan.ranges[i];
    const double a = scan.angles[i];
    if (!std::isfinite(r) || !std::isfinite(a) || r < min_range || r >= max_range)
    {
      continue;
    }
    endpoints_.push_back(transformPoint(laser_in_base_, Eigen::Vector2d(r * std::cos(a), r * std::sin(a))));
  }
  out.beams_used = static_cast<int>(endpoints_.size());
  return true;
}

double Localizer::annealingScale()
{
  // Annealing (not in amcl): while the particles are spread wider than laser_sigma_hit, the product model's log
  // likelihood is scaled by (sigma_hit / sigma_eff)^2 with sigma_eff = their position spread, clamped to
  // laser_sigma_hit_max. This is the Gaussian term's likelihood for sigma_eff, so a particle 20 cm from the truth is
  // not outscored by a wrong pose during global localisation; once the set has converged, sigma_eff = sigma_hit.
  const PoseCluster all = particleStatistics(filter_.particles());
  const double spread = std::sqrt(std::max(0.0, all.covariance(0, 0) + all.covariance(1, 1)));
  converged_ = spread <= CONVERGED_SPREAD_M;
  if (model_type_ != LaserModelType::LIKELIHOOD_FIELD_PROB || !(params_.laser_sigma_hit_max > params_.laser_sigma_hit))
  {
    return 1.0;
  }
  const double sigma_eff = std::min(params_.laser_sigma_hit_max, std::max(params_.laser_sigma_hit, spread));
  return (params_.laser_sigma_hit / sigma_eff) * (params_.laser_sigma_hit / sigma_eff);
}

bool Localizer::acceptFit(double best_fit)
{
  // Only a localised filter has a reference, and only the product model a per-beam fit; a run of outlier scans longer
  // than laser_outlier_max_scans is believed (the robot may have been carried off: recovery must see it).
  const bool outlier = params_.laser_outlier_drop > 0.0 && model_type_ == LaserModelType::LIKELIHOOD_FIELD_PROB &&
                       converged_ && have_reference_fit_ && best_fit < reference_fit_ - params_.laser_outlier_drop;
  if (outlier && outlier_run_ < params_.laser_outlier_max_scans)
  {
    ++outlier_run_;
    return false;
  }
  if (outlier)
  {
    // The run is over and the scans are believed from here on: the old reference says how well the filter fitted
    // where it was, not where the scans now place it, so it is learnt anew (else the next scan of the same kind is
    // gated again, and recovery sees one scan in every laser_outlier_max_scans + 1).
    have_reference_fit_ = false;
  }
  outlier_run_ = 0;
  if (converged_)
  {
    reference_fit_ =
        have_reference_fit_ ? reference_fit_ + REFERENCE_FIT_ALPHA * (best_fit - reference_fit_) : best_fit;
    have_reference_fit_ = true;
  }
  return true;
}

void Localizer::resampleIfDue(const SensorUpdateStats& stats, double scale, ScanOutcome& out)
{
  // Selective resampling (not in amcl): with resample_min_ess > 0, only when the effective sample size has fallen
  // below that fraction of the set, so that weights keep accumulating the evidence of several scans while they are
  // still spread (global localisation) instead of collapsing onto the first good-looking mode.
  const bool degenerate = params_.resample_min_ess <= 0.0 ||
                          stats.effective_sample_size < params_.resample_min_ess * filter_.particles().size();
  if (++updates_since_resample_ < params_.resample_interval || !degenerate)
  {
    return;
  }
  updates_since_resample_ = 0;
  // Random particles only when the filter believes it is localised (a compact set) but fits worse than it used to:
  // a set that is still spread needs no more spreading.
  const bool recovery = params_.recovery_alpha_slow > 0.0 && params_.recovery_alpha_fast > 0.0 && converged_;
  out.random_particles = filter_.resample(
      rng_, recovery ? ParticleFilter::PoseSampler([this](std::mt19937& rng) { return randomFreePose(rng); })
                     : ParticleFilter::PoseSampler());
  out.resampled = true;
  if (scale < 1.0)
  {
    roughen(params_.laser_sigma_hit);
  }
}
}  // namespace localization
}  // namespace alandr
