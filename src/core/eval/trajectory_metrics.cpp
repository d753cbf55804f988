// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/eval/trajectory_metrics.h"

#include <cmath>
#include <stdexcept>

namespace alandr
{
namespace eval
{
namespace
{
void meanStd(const std::vector<double>& v, double& mean, double& stddev)
{
  mean = 0.0;
  stddev = 0.0;
  if (v.empty())
  {
    return;
  }
  for (double x : v)
  {
    mean += x;
  }
  mean /= static_cast<double>(v.size());
  for (double x : v)
  {
    stddev += (x - mean) * (x - mean);
  }
  stddev = std::sqrt(stddev / static_cast<double>(v.size()));
}

/// The sums of the closed-form 2-D alignment over the positions, each centred on its mean.
struct CentredSums
{
  Eigen::Vector2d mean_estimate{0.0, 0.0}, mean_reference{0.0, 0.0};
  double dot = 0.0;        ///< sum e . r
  double cross = 0.0;      ///< sum e x r
  double estimate2 = 0.0;  ///< sum |e|^2
};

CentredSums centredSums(const std::vector<Pose2D>& estimate, const std::vector<Pose2D>& reference)
{
  CentredSums c;
  const size_t n = estimate.size();
  for (size_t i = 0; i < n; ++i)
  {
    c.mean_estimate += Eigen::Vector2d(estimate[i].x, estimate[i].y);
    c.mean_reference += Eigen::Vector2d(reference[i].x, reference[i].y);
  }
  c.mean_estimate /= static_cast<double>(n);
  c.mean_reference /= static_cast<double>(n);
  for (size_t i = 0; i < n; ++i)
  {
    const Eigen::Vector2d e = Eigen::Vector2d(estimate[i].x, estimate[i].y) - c.mean_estimate;
    const Eigen::Vector2d r = Eigen::Vector2d(reference[i].x, reference[i].y) - c.mean_reference;
    c.dot += e.dot(r);
    c.cross += e.x() * r.y() - e.y() * r.x();
    c.estimate2 += e.squaredNorm();
  }
  return c;
}

/// The least-squares rigid transform T (rotation + translation) minimising sum |ref_i - T(est_i)|^2 over the n >= 1
/// positions the sums are of (2-D Horn: theta = atan2(sum cross, sum dot)); one pose gives the pure translation.
Pose2D rigidAlignment(const CentredSums& c, size_t n)
{
  const double theta = (n < 2 || (c.dot == 0.0 && c.cross == 0.0)) ? 0.0 : std::atan2(c.cross, c.dot);
  const double cs = std::cos(theta), sn = std::sin(theta);
  const Eigen::Vector2d& me = c.mean_estimate;
  const Eigen::Vector2d t = c.mean_reference - Eigen::Vector2d(cs * me.x() - sn * me.y(), sn * me.x() + cs * me.y());
  return Pose2D(t.x(), t.y(), theta);
}
}  // namespace

TrajectoryErrors evaluateTrajectory(const std::vector<Pose2D>& estimate, const std::vector<Pose2D>& reference,
                                    const MetricsParams& params)
{
  if (estimate.size() != reference.size())
  {
    throw std::invalid_argument("evaluateTrajectory: estimate has " + std::to_string(estimate.size()) +
                                " poses, reference " + std::to_string(reference.size()));
  }
  TrajectoryErrors out;
  const size_t n = estimate.size();
  out.poses = static_cast<int>(n);
  if (n == 0)
  {
    return out;
  }
  const CentredSums sums = centredSums(estimate, reference);
  out.alignment = rigidAlignment(sums, n);
  // Umeyama's similarity scale s = |(sum dot, sum cross)| / sum |e|^2 maps the estimate onto the reference; its
  // inverse is the estimate's size against the reference's.
  const double overlap = std::hypot(sums.dot, sums.cross);
  out.estimate_scale = n >= 2 && overlap > 0.0 ? sums.estimate2 / overlap : std::nan("");
  double sq = 0.0, sq_raw = 0.0;
  for (size_t i = 0; i < n; ++i)
  {
    const Pose2D a = compose(out.alignment, estimate[i]);
    sq += std::pow(a.x - reference[i].x, 2) + std::pow(a.y - reference[i].y, 2);
    sq_raw += std::pow(estimate[i].x - reference[i].x, 2) + std::pow(estimate[i].y - reference[i].y, 2);
  }
  out.ate_rmse_m = std::sqrt(sq / static_cast<double>(n));
  out.ate_unaligned_rmse_m = std::sqrt(sq_raw / static_cast<double>(n));

  // RPE over ~rpe_distance_m of reference travel.
  std::vector<double> travel(n, 0.0);
  for (size_t i = 1; i < n; ++i)
  {
    travel[i] = travel[i - 1] + std::hypot(reference[i].x - reference[i - 1].x, reference[i].y - reference[i - 1].y);
  }
  std::vector<double> et, er;
  size_t j = 0;
  for (size_t i = 0; i < n; ++i)
  {
    if (j <= i)
    {
      j = i + 1;
    }
    while (j < n && travel[j] - travel[i] < params.rpe_distance_m)
    {
      ++j;
    }
    if (j >= n)
    {
      break;
    }
    const Pose2D err = between(between(reference[i], reference[j]), between(estimate[i], estimate[j]));
    et.push_back(translationNorm(err));
    er.push_back(std::abs(rad2deg(err.theta)));
  }
  out.rpe_pairs = static_cast<int>(et.size());
  meanStd(et, out.rpe_trans_mean_m, out.rpe_trans_std_m);
  meanStd(er, out.rpe_rot_mean_deg, out.rpe_rot_std_deg);

  for (size_t k = 0; k + 1 < n; ++k)
  {
    const Pose2D err = between(between(reference[k], reference[k + 1]), between(estimate[k], estimate[k + 1]));
    if (translationNorm(err) > params.lost_trans_m || std::abs(rad2deg(err.theta)) > params.lost_rot_deg)
    {
      ++out.off_pairs;
    }
  }
  out.off_fraction = n > 1 ? static_cast<double>(out.off_pairs) / static_cast<double>(n - 1) : 0.0;
  out.lost = out.off_fraction > params.lost_fraction;
  return out;
}
}  // namespace eval
}  // namespace alandr
