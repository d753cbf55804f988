// SPDX-License-Identifier: BSD-3-Clause
// CARMEN log reader (plain or gzip-compressed) for the Radish "corrected" logs (/work/shared/datasets/README.md).
//
// Steps: (1) read PARAM robot_frontlaser_offset; (2) for every FLASER line keep the ranges, the beam angles
// (first at -90 deg, 1 deg spacing for 180/181 readings, 0.5 deg for 360/361, else 180 deg spread evenly), the
// timestamp and the corrected pose as *reference only*; (3) rebuild a wheel-odometry track from the ODOM lines by
// chaining increments: in the corrected files the first ODOM after each FLASER is reset to the corrected pose, so the
// increment from scan k to k+1 is inverse(anchor_k) * last_odom_before_{k+1}, where anchor_k is that reset line (or,
// in a log without resets, the last ODOM line before scan k). The FLASER odom_x/y/theta fields are never used.
#ifndef ALANDR_IO_CARMEN_H
#define ALANDR_IO_CARMEN_H

#include <istream>
#include <string>
#include <vector>

#include "alandr/common/pose2d.h"

namespace alandr
{
namespace io
{
/// One FLASER record.
struct CarmenScan
{
  double timestamp = 0.0;      ///< s, ipc_timestamp of the FLASER line (may step backwards in some logs)
  std::vector<double> ranges;  ///< m, as logged (no-returns are >= no_return_range, typically 81.9)
  std::vector<double> angles;  ///< rad, in the laser frame, same length as ranges
  Pose2D reference_pose;       ///< corrected robot pose: evaluation reference, never an input
  Pose2D odom_pose;            ///< chained wheel odometry of the robot at this scan (starts at the first ODOM)
  bool has_odom = false;       ///< false when no ODOM line preceded this scan
};

/// A parsed log.
struct CarmenLog
{
  std::vector<CarmenScan> scans;
  double frontlaser_offset_m = 0.0;   ///< laser is this far ahead of the robot centre, along x
  int time_backsteps = 0;             ///< number of FLASER timestamps that went backwards
  int skipped_lines = 0;              ///< malformed FLASER/ODOM lines skipped
  std::vector<std::string> warnings;  ///< one message per skipped line / oddity (first 20), for the caller to log
};

/// Readings at or above this are no-returns in CARMEN logs (README: 50 m and more).
constexpr double CARMEN_NO_RETURN_RANGE = 50.0;

/// Beam angles of a CARMEN front laser with n readings (rad, laser frame). Example: n = 180 gives -pi/2 ... +89 deg.
std::vector<double> carmenBeamAngles(int n);

/// Parses a log from a stream (plain text). Throws std::runtime_error naming the source when nothing is readable.
CarmenLog readCarmenLog(std::istream& in, const std::string& source_name = "<stream>");

/// Reads FILE (.log or .log.gz, detected by the gzip magic bytes). Throws std::runtime_error naming the file.
CarmenLog readCarmenLogFile(const std::string& path);
}  // namespace io
}  // namespace alandr

#endif  // ALANDR_IO_CARMEN_H
