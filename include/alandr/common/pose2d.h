// SPDX-License-Identifier: BSD-3-Clause
// Planar rigid transform / pose (x, y, theta) with SE(2) composition, as in Prob. Robotics ch. 5 and REP 103.
// Header-only on purpose: these are called per beam and per particle in hot loops.
#ifndef ALANDR_COMMON_POSE2D_H
#define ALANDR_COMMON_POSE2D_H

#include <Eigen/Core>
#include <cmath>

#include "alandr/common/angles.h"

namespace alandr
{
/// A pose of frame B in frame A (T_A_B): position (m) and heading (rad, normalised to (-pi, pi] by the helpers).
struct Pose2D
{
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;

  Pose2D() = default;
  Pose2D(double x_m, double y_m, double theta_rad) : x(x_m), y(y_m), theta(theta_rad) {}
};

/// T_A_C = T_A_B * T_B_C. Example: compose({1,0,pi/2}, {1,0,0}) == {1,1,pi/2}.
inline Pose2D compose(const Pose2D& a_b, const Pose2D& b_c)
{
  const double c = std::cos(a_b.theta), s = std::sin(a_b.theta);
  return Pose2D(a_b.x + c * b_c.x - s * b_c.y, a_b.y + s * b_c.x + c * b_c.y, normalizeAngle(a_b.theta + b_c.theta));
}

/// T_B_A from T_A_B. Example: inverse({1,0,pi/2}) == {0,1,-pi/2}.
inline Pose2D inverse(const Pose2D& a_b)
{
  const double c = std::cos(a_b.theta), s = std::sin(a_b.theta);
  return Pose2D(-c * a_b.x - s * a_b.y, s * a_b.x - c * a_b.y, normalizeAngle(-a_b.theta));
}

/// Relative motion from pose a to pose b, both in the same frame: inverse(a) * b (the odometry increment).
inline Pose2D between(const Pose2D& a, const Pose2D& b)
{
  return compose(inverse(a), b);
}

/// Maps a point given in frame B into frame A using T_A_B.
inline Eigen::Vector2d transformPoint(const Pose2D& a_b, const Eigen::Vector2d& p_b)
{
  const double c = std::cos(a_b.theta), s = std::sin(a_b.theta);
  return Eigen::Vector2d(a_b.x + c * p_b.x() - s * p_b.y(), a_b.y + s * p_b.x() + c * p_b.y());
}

/// Translation length of a pose/increment (m).
inline double translationNorm(const Pose2D& p)
{
  return std::hypot(p.x, p.y);
}
}  // namespace alandr

#endif  // ALANDR_COMMON_POSE2D_H
