// SPDX-License-Identifier: BSD-3-Clause
// One scan of a recorded run (a CARMEN log or a bag), with the poses that go with it: what slam_bench feeds the core.
#ifndef ALANDR_SLAM_LOGGED_SCAN_H
#define ALANDR_SLAM_LOGGED_SCAN_H

#include "alandr/common/pose2d.h"
#include "alandr/slam/scan_filter.h"

namespace alandr
{
namespace slam
{
struct LoggedScan
{
  double stamp = 0.0;  ///< s
  RawScan raw;
  Pose2D laser_in_base;
  bool has_odom = false;
  Pose2D odom;  ///< base in odom at the stamp
  bool has_reference = false;
  Pose2D reference;  ///< base in the reference frame (corrected pose or ground truth): evaluation only
};
}  // namespace slam
}  // namespace alandr

#endif  // ALANDR_SLAM_LOGGED_SCAN_H
