// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/slam/scan_matcher.h"

#include "alandr/slam/scan_sampling.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <Eigen/Dense>
#include <cmath>
#include <type_traits>
#include <vector>

namespace alandr
{
namespace slam
{
MapSample interpolate(const grid::OccupancyGrid& grid, const Eigen::Vector2d& p_map)
{
  MapSample s;
  const double u = p_map.x() - 0.5, v = p_map.y() - 0.5;
  const double fu = std::floor(u), fv = std::floor(v);
  const int x0 = static_cast<int>(fu), y0 = static_cast<int>(fv);
  const int sx = grid.limits().sizeX(), sy = grid.limits().sizeY();
  if (x0 < 0 || y0 < 0 || x0 + 1 >= sx || y0 + 1 >= sy)
  {
    s.value = grid.unknownMatchValue();
    return s;
  }
  const float* p = grid.matchValues() + static_cast<size_t>(y0) * static_cast<size_t>(sx) + x0;
  const double m00 = p[0], m10 = p[1], m01 = p[sx], m11 = p[sx + 1];
  const double a = u - fu, b = v - fv;
  // Eq. 6-7 of Kohlbrecher et al.: value and partial derivatives of the bilinear patch.
  // Kept in step with samplePoints (scan_sampling.cpp), which ScanMatcher::match uses.
  s.value = b * (a * m11 + (1 - a) * m01) + (1 - b) * (a * m10 + (1 - a) * m00);
  s.gradient.x() = b * (m11 - m01) + (1 - b) * (m10 - m00);
  s.gradient.y() = a * (m11 - m10) + (1 - a) * (m01 - m00);
  return s;
}

Eigen::Matrix3d covarianceFromHessian(const Eigen::Matrix3d& hessian, double residual_variance)
{
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(0.5 * (hessian + hessian.transpose()));
  Eigen::Vector3d ev = es.eigenvalues();
  const double floor_value = std::max(1e-12, 1e-9 * ev.maxCoeff());
  for (int i = 0; i < 3; ++i)
  {
    ev[i] = std::max(ev[i], floor_value);
  }
  const double s2 = std::max(residual_variance, 1e-6);
  return es.eigenvectors() * (s2 * ev.cwiseInverse()).asDiagonal() * es.eigenvectors().transpose();
}

namespace
{
struct Evaluation
{
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  double cost = 0.0;
  double score = 0.0;
  double sum_r2 = 0.0;
  int used = 0;
};
}  // namespace

MatchResult ScanMatcher::match(const grid::OccupancyGrid& grid, const std::vector<Eigen::Vector2d>& points_base,
                               const Pose2D& seed, int iterations, const Pose2D& prior, bool with_covariance) const
{
  MatchResult r;
  r.pose = seed;
  const double res = grid.limits().resolution();
  const Eigen::Vector2d origin = grid.limits().origin();
  const double huber = params_.huber_delta;
  const double max_step = params_.max_step_trans_m;
  const bool use_prior = params_.prior_weight_trans > 0.0 || params_.prior_weight_rot > 0.0;
  const Eigen::Vector3d wp(params_.prior_weight_trans, params_.prior_weight_trans, params_.prior_weight_rot);

  // The grid's part of the point loop's frame; each evaluation adds its pose (heading, position in cells).
  SampleFrame grid_frame;
  grid_frame.cells = grid.matchValues();
  grid_frame.stride = static_cast<size_t>(grid.limits().sizeX());
  grid_frame.max_u = grid.limits().sizeX() - 1;
  grid_frame.max_v = grid.limits().sizeY() - 1;
  grid_frame.inv_res = 1.0 / res;
  grid_frame.outside = grid.unknownMatchValue();
  const double min_step2 = params_.min_step_trans_m * params_.min_step_trans_m;

  // The point loop is instantiated with and without the Huber weight: without it (the default) w = 1 and the
  // weighted products are the plain ones, so both give the same numbers and the common case skips the weighting.
  // Two passes: (1) interpolation per point into a small buffer (samplePoints), (2) the Hessian sums. One fused loop
  // needs more live values than x86-64 has registers and spilled its accumulators on every point; the sums are taken in
  // the same order, so the numbers are the same.
  thread_local std::vector<double> terms;  // per used point: gx, gy, jt (per metre), residual
  if (terms.size() < 4 * (points_base.size() + 1))
  {
    terms.resize(4 * (points_base.size() + 1));
  }
  auto evaluate_with = [&](auto huber_on, const Pose2D& pose)
  {
    constexpr bool HUBER = decltype(huber_on)::value;
    Evaluation e;
    SampleFrame f = grid_frame;
    f.c = std::cos(pose.theta);
    f.s = std::sin(pose.theta);
    f.ox = (pose.x - origin.x()) * f.inv_res - 0.5;
    f.oy = (pose.y - origin.y()) * f.inv_res - 0.5;
    double score = 0.0;
    const int used = samplePoints(f, points_base.data(), points_base.size(), terms.data(), score);
    const double* const t = terms.data();
    double h00 = 0, h01 = 0, h02 = 0, h11 = 0, h12 = 0, h22 = 0, g0 = 0, g1 = 0, g2 = 0;
    double cost = 0.0, sum_r2 = 0.0;
#if defined(__SSE2__)
    constexpr bool PAIRED = !HUBER;
#else
    constexpr bool PAIRED = false;
#endif
    if constexpr (PAIRED)
    {
#if defined(__SSE2__)
      // The ten sums in five pairs of SSE2 lanes: each lane does the scalar loop's multiply and add in the same
      // order, so the sums are the same to the last bit (no FMA without -mfma); half the arithmetic instructions.
      __m128d a_h00_h01 = _mm_setzero_pd(), a_h02_h11 = _mm_setzero_pd(), a_h12_h22 = _mm_setzero_pd();
      __m128d a_g0_g1 = _mm_setzero_pd(), a_g2_r2 = _mm_setzero_pd();
      for (int k = 0; k < used; ++k)
      {
        const __m128d gxy = _mm_loadu_pd(t + 4 * k);      // gx, gy
        const __m128d jr = _mm_loadu_pd(t + 4 * k + 2);   // jt, resid
        const __m128d gxgx = _mm_unpacklo_pd(gxy, gxy);   // gx, gx
        const __m128d jtgy = _mm_shuffle_pd(jr, gxy, 2);  // jt, gy
        const __m128d gyjt = _mm_shuffle_pd(gxy, jr, 1);  // gy, jt
        const __m128d jtjt = _mm_unpacklo_pd(jr, jr);     // jt, jt
        const __m128d rr = _mm_unpackhi_pd(jr, jr);       // resid, resid
        a_h00_h01 = _mm_add_pd(a_h00_h01, _mm_mul_pd(gxgx, gxy));
        a_h02_h11 = _mm_add_pd(a_h02_h11, _mm_mul_pd(gxy, jtgy));
        a_h12_h22 = _mm_add_pd(a_h12_h22, _mm_mul_pd(gyjt, jtjt));
        a_g0_g1 = _mm_add_pd(a_g0_g1, _mm_mul_pd(gxy, rr));
        a_g2_r2 = _mm_add_pd(a_g2_r2, _mm_mul_pd(jr, rr));
      }
      double v[2];
      _mm_storeu_pd(v, a_h00_h01);
      h00 = v[0];
      h01 = v[1];
      _mm_storeu_pd(v, a_h02_h11);
      h02 = v[0];
      h11 = v[1];
      _mm_storeu_pd(v, a_h12_h22);
      h12 = v[0];
      h22 = v[1];
      _mm_storeu_pd(v, a_g0_g1);
      g0 = v[0];
      g1 = v[1];
      _mm_storeu_pd(v, a_g2_r2);
      g2 = v[0];
      sum_r2 = v[1];
#endif
    }
    else
    {  // with w = 1 (no Huber) the same numbers as the paired sums
      for (int k = 0; k < used; ++k)
      {
        const double* q = t + 4 * k;
        const double gx = q[0], gy = q[1], jt = q[2], resid = q[3];
        sum_r2 += resid * resid;
        const double w = std::abs(resid) > huber ? huber / std::abs(resid) : 1.0;
        cost += w * resid * resid;
        const double wgx = gx * w, wgy = gy * w, wjt = jt * w;
        h00 += wgx * gx;
        h01 += wgx * gy;
        h02 += wgx * jt;
        h11 += wgy * gy;
        h12 += wgy * jt;
        h22 += wjt * jt;
        g0 += wgx * resid;
        g1 += wgy * resid;
        g2 += wjt * resid;
      }
    }
    e.H << h00, h01, h02, h01, h11, h12, h02, h12, h22;
    e.g << g0, g1, g2;
    e.cost = HUBER ? cost : sum_r2;
    e.sum_r2 = sum_r2;
    e.used = used;
    e.score = points_base.empty() ? 0.0 : score / static_cast<double>(points_base.size());
    if (use_prior)
    {
      const Eigen::Vector3d d(prior.x - pose.x, prior.y - pose.y, angleDiff(prior.theta, pose.theta));
      e.H += wp.asDiagonal();
      e.g += wp.cwiseProduct(d);
      e.cost += d.dot(wp.cwiseProduct(d));
    }
    return e;
  };
  auto evaluate = [&](const Pose2D& pose)
  { return huber < 1.0 ? evaluate_with(std::true_type(), pose) : evaluate_with(std::false_type(), pose); };

  Evaluation cur = evaluate(r.pose);
  double lambda = 0.0;  // Levenberg-Marquardt damping: 0 = plain Gauss-Newton (hector); raised when a step fails
  for (int it = 0; it < iterations; ++it)
  {
    if (cur.used == 0)
    {
      break;  // nothing to match against
    }
    Eigen::Matrix3d A = cur.H;
    A.diagonal() *= 1.0 + lambda;
    // A tiny ridge keeps an unobservable direction (e.g. rotation about a single point) from blocking the others.
    A.diagonal().array() += 1e-9 * (1.0 + cur.H.diagonal().maxCoeff());
    Eigen::Vector3d d = A.ldlt().solve(cur.g);
    if (!d.allFinite())
    {
      r.degenerate = true;
      break;
    }
    const double tn = std::sqrt(d.x() * d.x() + d.y() * d.y());
    if (tn > max_step)
    {
      d *= max_step / tn;
    }
    const Pose2D trial(r.pose.x + d.x(), r.pose.y + d.y(), normalizeAngle(r.pose.theta + d.z()));
    Evaluation next = evaluate(trial);
    ++r.iterations;
    const bool small = d.x() * d.x() + d.y() * d.y() < min_step2 && std::abs(d.z()) < params_.min_step_rot_rad;
    if (next.cost <= cur.cost || next.used > cur.used + cur.used / 4)
    {
      r.pose = trial;
      cur = next;
      lambda = lambda < 1e-3 ? 0.0 : lambda * 0.25;
    }
    else
    {
      lambda = lambda == 0.0 ? 0.1 : lambda * 4.0;  // overshoot (GN with residuals at the optimum): damp and retry
    }
    if (small)
    {
      r.converged = true;
      break;
    }
  }
  r.hessian = cur.H;
  r.score = cur.score;
  r.points = cur.used;
  if (cur.used < 3)
  {
    r.degenerate = true;
  }
  if (with_covariance)
  {
    r.covariance = covarianceFromHessian(r.hessian, cur.used > 3 ? cur.sum_r2 / (cur.used - 3) : 1.0);
  }
  return r;
}
}  // namespace slam
}  // namespace alandr
