// SPDX-License-Identifier: BSD-3-Clause
// Angle helpers (REP 103: radians, counter-clockwise positive). ROS-free, header-only: tiny and hot.
#ifndef ALANDR_COMMON_ANGLES_H
#define ALANDR_COMMON_ANGLES_H

#include <cmath>

namespace alandr
{
constexpr double PI = 3.14159265358979323846;

/// Wraps an angle to (-pi, pi]. Example: normalizeAngle(3*pi/2) == -pi/2.
inline double normalizeAngle(double angle_rad)
{
  double a = std::fmod(angle_rad + PI, 2.0 * PI);
  if (a <= 0.0)
  {
    a += 2.0 * PI;
  }
  return a - PI;
}

/// Smallest signed difference a - b wrapped to (-pi, pi]. Example: angleDiff(-3.1, 3.1) ~= 0.083.
inline double angleDiff(double a_rad, double b_rad)
{
  return normalizeAngle(a_rad - b_rad);
}

inline double deg2rad(double deg)
{
  return deg * PI / 180.0;
}

inline double rad2deg(double rad)
{
  return rad * 180.0 / PI;
}
}  // namespace alandr

#endif  // ALANDR_COMMON_ANGLES_H
