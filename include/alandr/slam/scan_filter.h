// SPDX-License-Identifier: BSD-3-Clause
// Validation and filtering of one planar laser scan before SLAM (ROS-free, so every bad-input case is unit-tested).
// Steps: (1) reject the scan when its geometry is unusable (no beams, non-finite or zero angle increment, a ranges
// array whose length disagrees with angle_min/angle_max/angle_increment or with explicit angles); (2) drop each beam
// that is NaN, +-inf (REP 117: +inf = no return), <= 0, outside [range_min, range_max], closer than laser_min_dist or
// farther than laser_max_dist, counting each reason; (3) turn the kept beams into points in the base frame.
// Intensities of another length than ranges are ignored with a warning, never fatal.
#ifndef ALANDR_SLAM_SCAN_FILTER_H
#define ALANDR_SLAM_SCAN_FILTER_H

#include <Eigen/Core>
#include <string>
#include <vector>

#include "alandr/common/pose2d.h"

namespace alandr
{
namespace slam
{
struct ScanFilterParams
{
  double laser_min_dist = 0.4;   ///< m, hector's default: closer end points are dropped (robot body)
  double laser_max_dist = 30.0;  ///< m, hector's default: farther end points are dropped
};

/// A scan as a sensor gives it (sensor_msgs/LaserScan fields, or a CARMEN record with explicit angles).
struct RawScan
{
  double angle_min = 0.0;        ///< rad
  double angle_max = 0.0;        ///< rad (checked against the length when angles is empty)
  double angle_increment = 0.0;  ///< rad
  double range_min = 0.0;        ///< m
  double range_max = 1e9;        ///< m
  std::vector<float> ranges;     ///< m
  size_t intensities_size = 0;   ///< length of the intensities array (0 = none)
  std::vector<double> angles;    ///< optional explicit beam angles (rad); overrides angle_min/increment
};

struct FilteredScan
{
  bool ok = false;                           ///< false: the whole scan is unusable, see error
  std::string error;                         ///< why the scan was rejected (names the field and value)
  std::vector<std::string> warnings;         ///< non-fatal oddities (e.g. intensities length)
  std::vector<Eigen::Vector2d> points_base;  ///< kept end points in the base frame (m)
  int beams = 0;
  int dropped_nan = 0;
  int dropped_inf = 0;
  int dropped_nonpositive = 0;
  int dropped_out_of_sensor_range = 0;  ///< outside [range_min, range_max]
  int dropped_min_dist = 0;             ///< below laser_min_dist
  int dropped_max_dist = 0;             ///< above laser_max_dist
};

/// Validates and filters 'scan' taken by a laser at 'laser_in_base'. Never throws on bad data.
FilteredScan filterScan(const RawScan& scan, const Pose2D& laser_in_base, const ScanFilterParams& params);

/// Thins points in scan order: a point is kept when it lies at least 'spacing' (m) from the last one kept (the first
/// is always kept; spacing 0 keeps every point). Writes into 'out', which is cleared first.
void thinPoints(const std::vector<Eigen::Vector2d>& points, double spacing, std::vector<Eigen::Vector2d>& out);
}  // namespace slam
}  // namespace alandr

#endif  // ALANDR_SLAM_SCAN_FILTER_H
