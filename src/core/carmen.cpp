// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/io/carmen.h"

#include <zlib.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace alandr
{
namespace io
{
namespace
{
constexpr size_t MAX_WARNINGS = 20;

void warn(CarmenLog& log, const std::string& msg)
{
  if (log.warnings.size() < MAX_WARNINGS)
  {
    log.warnings.push_back(msg);
  }
}

bool samePose(const Pose2D& a, const Pose2D& b)
{
  return std::abs(a.x - b.x) < 1e-6 && std::abs(a.y - b.y) < 1e-6 && std::abs(angleDiff(a.theta, b.theta)) < 1e-6;
}

std::string gunzipFile(const std::string& path)
{
  gzFile f = gzopen(path.c_str(), "rb");
  if (!f)
  {
    throw std::runtime_error("carmen: cannot open '" + path + "'");
  }
  std::string out;
  char buf[1 << 16];
  int n;
  while ((n = gzread(f, buf, sizeof(buf))) > 0)
  {
    out.append(buf, static_cast<size_t>(n));
  }
  int err = 0;
  const char* msg = gzerror(f, &err);
  const bool failed = n < 0 || (err != Z_OK && err != Z_STREAM_END);
  const std::string err_msg = msg ? msg : "";
  gzclose(f);
  if (failed)
  {
    throw std::runtime_error("carmen: decompression of '" + path + "' failed: " + err_msg);
  }
  return out;
}
}  // namespace

std::vector<double> carmenBeamAngles(int n)
{
  std::vector<double> angles;
  if (n <= 0)
  {
    return angles;
  }
  double step;
  if (n == 180 || n == 181)
  {
    step = deg2rad(1.0);
  }
  else if (n == 360 || n == 361)
  {
    step = deg2rad(0.5);
  }
  else
  {
    step = n > 1 ? PI / (n - 1) : 0.0;
  }
  angles.reserve(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i)
  {
    angles.push_back(-PI / 2.0 + i * step);
  }
  return angles;
}

CarmenLog readCarmenLog(std::istream& in, const std::string& source_name)
{
  CarmenLog log;
  std::string line;
  int line_no = 0;

  // Odometry chaining state.
  bool have_odom = false;     // any ODOM seen
  Pose2D last_odom;           // most recent ODOM line
  bool have_anchor = false;   // anchor_k defined for the current inter-scan interval
  Pose2D anchor;              // raw-odometry frame pose at the last scan (reset line or last ODOM before it)
  Pose2D chained;             // chained odometry pose at the last scan
  bool expect_reset = false;  // next ODOM line directly follows a FLASER
  Pose2D last_reference;      // corrected pose of the last FLASER
  bool chained_started = false;
  double last_time = -1e300;

  while (std::getline(in, line))
  {
    ++line_no;
    if (line.empty() || line[0] == '#')
    {
      continue;
    }
    std::istringstream ss(line);
    std::string tag;
    ss >> tag;
    if (tag == "PARAM")
    {
      std::string name, value;
      ss >> name >> value;
      if (name == "robot_frontlaser_offset")
      {
        try
        {
          log.frontlaser_offset_m = std::stod(value);
        }
        catch (const std::exception&)
        {
          warn(log, source_name + ":" + std::to_string(line_no) + ": bad robot_frontlaser_offset '" + value + "'");
        }
      }
    }
    else if (tag == "ODOM")
    {
      Pose2D p;
      if (!(ss >> p.x >> p.y >> p.theta) || !std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.theta))
      {
        ++log.skipped_lines;
        warn(log, source_name + ":" + std::to_string(line_no) + ": malformed ODOM line skipped");
        continue;
      }
      if (expect_reset && chained_started && samePose(p, last_reference))
      {
        // Reset line: the raw odometry restarts from the corrected pose; it is the anchor of this interval.
        anchor = p;
        have_anchor = true;
      }
      expect_reset = false;
      last_odom = p;
      have_odom = true;
    }
    else if (tag == "FLASER")
    {
      int n = 0;
      if (!(ss >> n) || n <= 0 || n > 100000)
      {
        ++log.skipped_lines;
        warn(log, source_name + ":" + std::to_string(line_no) + ": FLASER with bad reading count skipped");
        continue;
      }
      CarmenScan scan;
      scan.ranges.resize(static_cast<size_t>(n));
      bool ok = true;
      for (int i = 0; i < n && ok; ++i)
      {
        ok = static_cast<bool>(ss >> scan.ranges[static_cast<size_t>(i)]);
      }
      double ox, oy, ot;
      ok = ok && static_cast<bool>(ss >> scan.reference_pose.x >> scan.reference_pose.y >> scan.reference_pose.theta);
      ok = ok && static_cast<bool>(ss >> ox >> oy >> ot >> scan.timestamp);
      if (!ok)
      {
        ++log.skipped_lines;
        warn(log, source_name + ":" + std::to_string(line_no) + ": truncated FLASER line skipped");
        continue;
      }
      scan.reference_pose.theta = normalizeAngle(scan.reference_pose.theta);
      scan.angles = carmenBeamAngles(n);
      if (scan.timestamp < last_time)
      {
        ++log.time_backsteps;
        warn(log, source_name + ":" + std::to_string(line_no) + ": time steps backwards by " +
                      std::to_string(last_time - scan.timestamp) + " s");
      }
      last_time = scan.timestamp;

      if (have_odom)
      {
        if (!chained_started)
        {
          // First scan: the chained track starts at the raw odometry read so far (relative to the first ODOM line).
          chained = last_odom;
          chained_started = true;
        }
        else
        {
          const Pose2D from = have_anchor ? anchor : last_odom;
          chained = compose(chained, between(from, last_odom));
        }
        scan.odom_pose = chained;
        scan.has_odom = true;
        anchor = last_odom;  // default anchor for logs without reset lines; replaced by a reset line if one follows
        have_anchor = true;
      }
      expect_reset = true;
      last_reference = scan.reference_pose;
      log.scans.push_back(std::move(scan));
    }
  }
  if (log.scans.empty())
  {
    throw std::runtime_error("carmen: no FLASER records in '" + source_name + "'");
  }
  return log;
}

CarmenLog readCarmenLogFile(const std::string& path)
{
  std::ifstream f(path, std::ios::binary);
  if (!f)
  {
    throw std::runtime_error("carmen: cannot open '" + path + "'");
  }
  unsigned char magic[2] = {0, 0};
  f.read(reinterpret_cast<char*>(magic), 2);
  f.close();
  if (magic[0] == 0x1f && magic[1] == 0x8b)
  {
    std::istringstream ss(gunzipFile(path));
    return readCarmenLog(ss, path);
  }
  std::ifstream text(path);
  return readCarmenLog(text, path);
}
}  // namespace io
}  // namespace alandr
