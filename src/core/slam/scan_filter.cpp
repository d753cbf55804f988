// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/slam/scan_filter.h"

#include <cmath>
#include <cstring>

namespace alandr
{
namespace slam
{
namespace
{
/// cos/sin of the beam angles of the last scan geometry seen on this thread: scans of one laser share it, and two
/// libm calls per beam were a visible part of the per-scan time. Same values as computing them each time.
struct BeamDirections
{
  bool explicit_angles = false;
  double angle_min = 0.0, angle_increment = 0.0;
  std::vector<double> angles, cos_a, sin_a;

  void update(const RawScan& scan, size_t n)
  {
    const bool ex = !scan.angles.empty();
    const bool same = cos_a.size() == n && ex == explicit_angles &&
                      (ex ? std::memcmp(angles.data(), scan.angles.data(), n * sizeof(double)) == 0
                          : angle_min == scan.angle_min && angle_increment == scan.angle_increment);
    if (same)
    {
      return;
    }
    explicit_angles = ex;
    angle_min = scan.angle_min;
    angle_increment = scan.angle_increment;
    angles = scan.angles;
    cos_a.resize(n);
    sin_a.resize(n);
    for (size_t i = 0; i < n; ++i)
    {
      const double a = ex ? scan.angles[i] : scan.angle_min + static_cast<double>(i) * scan.angle_increment;
      cos_a[i] = std::cos(a);
      sin_a[i] = std::sin(a);
    }
  }
};
}  // namespace

FilteredScan filterScan(const RawScan& scan, const Pose2D& laser_in_base, const ScanFilterParams& params)
{
  FilteredScan out;
  const size_t n = scan.ranges.size();
  out.beams = static_cast<int>(n);
  if (n == 0)
  {
    out.error = "scan has no ranges";
    return out;
  }
  const bool explicit_angles = !scan.angles.empty();
  if (explicit_angles)
  {
    if (scan.angles.size() != n)
    {
      out.error = "ranges has " + std::to_string(n) + " entries but angles has " + std::to_string(scan.angles.size());
      return out;
    }
  }
  else
  {
    if (!std::isfinite(scan.angle_min) || !std::isfinite(scan.angle_max) || !std::isfinite(scan.angle_increment) ||
        scan.angle_increment == 0.0)
    {
      out.error = "bad angles: angle_min " + std::to_string(scan.angle_min) + ", angle_max " +
                  std::to_string(scan.angle_max) + ", angle_increment " + std::to_string(scan.angle_increment);
      return out;
    }
    const double expected = (scan.angle_max - scan.angle_min) / scan.angle_increment + 1.0;
    // Drivers differ by one beam in how they count the end angle; more than that is a real mismatch.
    if (std::abs(expected - static_cast<double>(n)) > 1.01)
    {
      out.error = "ranges has " + std::to_string(n) + " entries but angle_min/angle_max/angle_increment imply " +
                  std::to_string(static_cast<long>(std::lround(expected)));
      return out;
    }
  }
  if (scan.intensities_size != 0 && scan.intensities_size != n)
  {
    out.warnings.push_back("intensities has " + std::to_string(scan.intensities_size) + " entries, ranges " +
                           std::to_string(n) + ": intensities ignored");
  }
  const bool sensor_limits_ok =
      std::isfinite(scan.range_min) && std::isfinite(scan.range_max) && scan.range_max > scan.range_min;
  if (!sensor_limits_ok)
  {
    out.warnings.push_back("range_min " + std::to_string(scan.range_min) + " / range_max " +
                           std::to_string(scan.range_max) + " unusable: only laser_min/max_dist applied");
  }
  out.points_base.reserve(n);
  thread_local BeamDirections dirs;
  dirs.update(scan, n);
  const double c = std::cos(laser_in_base.theta), s = std::sin(laser_in_base.theta);
  for (size_t i = 0; i < n; ++i)
  {
    const double r = scan.ranges[i];
    if (std::isnan(r))
    {
      ++out.dropped_nan;
      continue;
    }
    if (std::isinf(r))
    {
      ++out.dropped_inf;
      continue;
    }
    if (r <= 0.0)
    {
      ++out.dropped_nonpositive;
      continue;
    }
    if (sensor_limits_ok && (r < scan.range_min || r > scan.range_max))
    {
      ++out.dropped_out_of_sensor_range;
      continue;
    }
    if (r < params.laser_min_dist)
    {
      ++out.dropped_min_dist;
      continue;
    }
    if (r > params.laser_max_dist)
    {
      ++out.dropped_max_dist;
      continue;
    }
    const double lx = r * dirs.cos_a[i], ly = r * dirs.sin_a[i];
    out.points_base.emplace_back(laser_in_base.x + c * lx - s * ly, laser_in_base.y + s * lx + c * ly);
  }
  out.ok = true;
  return out;
}

void thinPoints(const std::vector<Eigen::Vector2d>& points, double spacing, std::vector<Eigen::Vector2d>& out)
{
  out.clear();
  const double d2 = spacing * spacing;
  for (const Eigen::Vector2d& p : points)
  {
    if (out.empty() || (p - out.back()).squaredNorm() >= d2)
    {
      out.push_back(p);
    }
  }
}
}  // namespace slam
}  // namespace alandr
