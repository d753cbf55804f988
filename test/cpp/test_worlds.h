// SPDX-License-Identifier: BSD-3-Clause
// Synthetic 2-D worlds made of line segments and an ideal range finder, shared by the gtests.
#ifndef ALANDR_TEST_TEST_WORLDS_H
#define ALANDR_TEST_TEST_WORLDS_H

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <vector>

#include "alandr/common/pose2d.h"

namespace alandr_test
{
struct Segment
{
  Eigen::Vector2d a, b;
};

/// Axis-aligned rectangle outline.
inline void addBox(std::vector<Segment>& w, double x0, double y0, double x1, double y1)
{
  w.push_back({{x0, y0}, {x1, y0}});
  w.push_back({{x1, y0}, {x1, y1}});
  w.push_back({{x1, y1}, {x0, y1}});
  w.push_back({{x0, y1}, {x0, y0}});
}

/// A 10 m x 8 m room with three obstacles (not symmetric, so the pose is observable).
inline std::vector<Segment> roomWorld()
{
  std::vector<Segment> w;
  addBox(w, -5, -4, 5, 4);
  addBox(w, 1.0, 1.0, 2.0, 1.6);
  addBox(w, -3.0, -2.5, -2.2, -1.0);
  w.push_back({{-1.0, 2.5}, {0.5, 3.2}});
  return w;
}

/// A 4 m x 3 m room with two obstacles (ranges of 1-2.5 m, as in a small office).
inline std::vector<Segment> smallRoomWorld()
{
  std::vector<Segment> w;
  addBox(w, -2.0, -1.5, 2.0, 1.5);
  addBox(w, 0.6, 0.4, 1.1, 0.8);
  w.push_back({{-1.4, -1.5}, {-0.9, -0.7}});
  return w;
}

/// A corridor along x: two long parallel walls 2 m apart, open (beyond range) at both ends.
inline std::vector<Segment> corridorWorld(double angle_rad = 0.0)
{
  std::vector<Segment> w;
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  auto rot = [&](double x, double y) { return Eigen::Vector2d(c * x - s * y, s * x + c * y); };
  w.push_back({rot(-50, -1), rot(50, -1)});
  w.push_back({rot(-50, 1), rot(50, 1)});
  return w;
}

/// Range of the first segment hit by the ray, +inf when none within max_range.
inline double castRay(const std::vector<Segment>& world, const Eigen::Vector2d& o, double angle, double max_range)
{
  const Eigen::Vector2d d(std::cos(angle), std::sin(angle));
  double best = std::numeric_limits<double>::infinity();
  for (const auto& sgm : world)
  {
    const Eigen::Vector2d e = sgm.b - sgm.a;
    const double den = d.x() * e.y() - d.y() * e.x();
    if (std::abs(den) < 1e-12)
    {
      continue;
    }
    const Eigen::Vector2d ao = sgm.a - o;
    const double t = (ao.x() * e.y() - ao.y() * e.x()) / den;
    const double u = (ao.x() * d.y() - ao.y() * d.x()) / den;
    if (t > 0 && u >= 0 && u <= 1 && t < best)
    {
      best = t;
    }
  }
  return best <= max_range ? best : std::numeric_limits<double>::infinity();
}

/// Scan end points in the base frame (laser at the base origin), n beams over [-fov/2, fov/2].
inline std::vector<Eigen::Vector2d> simulateScan(const std::vector<Segment>& world, const alandr::Pose2D& pose,
                                                 int n = 360, double fov = 2 * M_PI * 359.0 / 360.0,
                                                 double max_range = 30.0)
{
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i < n; ++i)
  {
    const double a = -fov / 2 + fov * i / (n - 1);
    const double r = castRay(world, Eigen::Vector2d(pose.x, pose.y), pose.theta + a, max_range);
    if (std::isfinite(r))
    {
      pts.emplace_back(r * std::cos(a), r * std::sin(a));
    }
  }
  return pts;
}
}  // namespace alandr_test

#endif  // ALANDR_TEST_TEST_WORLDS_H
