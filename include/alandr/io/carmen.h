// SPDX-License-Identifier: BSD-3-Clause
// CARMEN log reader (plain or gzip-compressed) for the Radish "corrected" logs (/work/shared/datasets/README.md).
//
// Steps: (1) read PARAM robot_frontlaser_offset; (2) for every FLASER line keep the ranges, the beam angles
// (first at -90 deg, 1 deg spacing for 180/181 readings, 0.5 deg for 360/361, else 180 deg spread evenly), the
// timestamp and the corrected pose as *reference only*; (3) rebuild a wheel-odometry track from the ODOM lines by
// chaining increments: in the corrected files the first ODOM after each FLASER is reset to the corrected pose, so the
// increment from scan k to k+1 is inverse(anchor_k) * last_odom_before_{k+1}, where anchor_k is that reset line (or,
// in a log without resets, the last ODOM line before scan k). The FLASER odom_x/y/theta fields are never used.
//
// Reader rules (the one description; carmen_to_bag.py's read_carmen follows them and points here):
// - Fields are split on ASCII white space. Tags other than PARAM, ODOM and FLASER (NEFF, ROBOTLASER1, RAWLASER, '#')
//   are ignored; so are PARAM lines other than robot_frontlaser_offset.
// - FLASER n r_1..r_n x y theta odom_x odom_y odom_theta ipc_timestamp ipc_hostname logger_timestamp: n is a whole
//   number from 1 to 100000, and the line has exactly n + 11 fields. ODOM x y theta tv rv accel ipc_timestamp
//   ipc_hostname logger_timestamp: exactly 10 fields. PARAM robot_frontlaser_offset VALUE [...].
// - Every field but the hostname is a number: digits, sign, '.', exponent (all of the field), or inf / infinity /
//   nan with an optional sign, in any case. The FLASER x y theta and ipc_timestamp, the ODOM x y theta and the laser
//   offset are also finite.
// - A range that is NaN is a no-return and becomes +inf (REP 117; like the logged 81.9, it is >= 50 m, which the
//   cores drop); other ranges are kept as logged (the cores drop <= 0, inf and beyond range_max).
// - A line that breaks a rule is skipped, with a warning "FILE:LINE: why" (the first 20 are kept) and counted by
//   reason: field_count, bad_beam_count, bad_number, non_finite (first broken rule, left to right).
// - A skipped FLASER does not leak its corrected pose into the odometry: in a log with reset lines, the first ODOM
//   line after it starts a new raw frame (the motion up to it is carried over the gap); a skipped reset line is
//   replaced by the corrected pose of its scan, which is what it holds.
// - A .gz (detected by its magic bytes) whose data ends early or is damaged: the lines read are kept, a cut-off last
//   line is dropped, a warning names the file and the line, and truncated_file counts 1. Nothing read: an exception.
// - No FLASER line accepted: an exception naming the file (and why, when lines were skipped or the file was cut).
// - Timestamps that step backwards are kept and counted (time_backsteps).
#ifndef ALANDR_IO_CARMEN_H
#define ALANDR_IO_CARMEN_H

#include <istream>
#include <map>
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
  std::vector<double> ranges;  ///< m, as logged; no-returns are >= CARMEN_NO_RETURN_RANGE (81.9, or +inf for NaN)
  std::vector<double> angles;  ///< rad, in the laser frame, same length as ranges
  Pose2D reference_pose;       ///< corrected robot pose: evaluation reference, never an input
  Pose2D odom_pose;            ///< chained wheel odometry of the robot at this scan (starts at the first ODOM)
  bool has_odom = false;       ///< false when no ODOM line preceded this scan
};

/// Reasons a line is skipped, in the order they are reported (see the reader rules above).
extern const std::vector<std::string> CARMEN_SKIP_REASONS;

/// A parsed log.
struct CarmenLog
{
  std::vector<CarmenScan> scans;
  double frontlaser_offset_m = 0.0;    ///< laser is this far ahead of the robot centre, along x
  int time_backsteps = 0;              ///< number of FLASER timestamps that went backwards
  int skipped_lines = 0;               ///< lines skipped, all reasons
  std::map<std::string, int> skipped;  ///< reason -> lines skipped; every CARMEN_SKIP_REASONS entry is present
  int nan_ranges = 0;                  ///< NaN ranges read as no-returns (+inf), in accepted scans
  bool truncated = false;              ///< the gzip data ended early or was damaged (see warnings)
  std::vector<std::string> warnings;   ///< one message per skipped line / oddity (the first 20), for the caller to log
  int warnings_not_kept = 0;           ///< warnings beyond those 20
};

/// Readings at or above this are no-returns in CARMEN logs (../shared/datasets/README.md: 50 m and more).
constexpr double CARMEN_NO_RETURN_RANGE = 50.0;

/// Beam angles of a CARMEN front laser with n readings (rad, laser frame). Example: n = 180 gives -pi/2 ... +89 deg.
std::vector<double> carmenBeamAngles(int n);

/// Parses a log from a stream (plain text). Throws std::runtime_error naming the source when no scan is accepted.
CarmenLog readCarmenLog(std::istream& in, const std::string& source_name = "<stream>");

/// Reads FILE (.log or .log.gz, detected by the gzip magic bytes). Throws std::runtime_error naming the file.
CarmenLog readCarmenLogFile(const std::string& path);

/// One line for the log: "read 905 scans; skipped 5 lines: field_count 3, bad_number 2[; 2 NaN ranges read as
/// no-returns][; 4 timestamps stepped back][; 3 more warnings not shown]". Always printed, so totals are never lost.
std::string carmenReadSummary(const CarmenLog& log);

/// JSON members for a bench: "skipped_lines": {"field_count": 3, ...every reason...}, "skipped_lines_total": 5
std::string carmenSkippedJson(const CarmenLog& log);
}  // namespace io
}  // namespace alandr

#endif  // ALANDR_IO_CARMEN_H
