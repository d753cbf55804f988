// SPDX-License-Identifier: BSD-3-Clause
// The first pass of a Gauss-Newton evaluation (ScanMatcher::match): every scan point moved into the map, its bilinear
// map value and gradient (Kohlbrecher et al. 2011, eqs. 6-7), and, per point with a gradient, the terms the Hessian
// sums need. A scalar loop and an AVX2 one (four points per step, chosen at run time when the CPU has AVX2): the
// AVX2 lanes do the scalar loop's operations in the same order without FMA, so both give the same numbers to the
// last bit and the choice never changes a pose.
#ifndef ALANDR_SLAM_SCAN_SAMPLING_H
#define ALANDR_SLAM_SCAN_SAMPLING_H

#include <Eigen/Core>
#include <cstddef>

namespace alandr
{
namespace slam
{
/// One evaluation's pose and grid, in the terms of the point loop.
struct SampleFrame
{
  const float* cells = nullptr;     ///< matching values, row-major, stride cells per row
  size_t stride = 0;                ///< grid width (cells)
  double max_u = 0.0, max_v = 0.0;  ///< sizeX - 1, sizeY - 1: a point samples only when u < max_u and v < max_v
  double inv_res = 0.0;             ///< cells per metre
  double c = 1.0, s = 0.0;          ///< cos, sin of the pose's heading
  double ox = 0.0, oy = 0.0;        ///< the pose's position in centre-based cell coordinates
  double outside = 0.5;             ///< the value of a point outside the grid: the grid's value of an unknown cell
};

/// Writes (gx, gy, jt, 1 - value) for every point inside the grid with a non-zero gradient into terms, 4 doubles per
/// point, in point order; gx, gy are per metre, jt = d value / d theta. terms must hold 4 * (n + 1) doubles (the AVX2
/// loop stores a row past the last kept one). Returns the number of points written; score gets the sum, in point
/// order, of the map values (f.outside for a point outside the grid).
int samplePoints(const SampleFrame& f, const Eigen::Vector2d* points, size_t n, double* terms, double& score);
/// The scalar loop alone (samplePoints uses it when the CPU lacks AVX2, and for the last n % 4 points).
int samplePointsScalar(const SampleFrame& f, const Eigen::Vector2d* points, size_t n, double* terms, double& score);
/// Does samplePoints run the AVX2 loop on this CPU?
bool samplingUsesAvx2();
}  // namespace slam
}  // namespace alandr

#endif  // ALANDR_SLAM_SCAN_SAMPLING_H
