// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/io/carmen.h"

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace alandr
{
namespace io
{
const std::vector<std::string> CARMEN_SKIP_REASONS = {"field_count", "bad_beam_count", "bad_number", "non_finite",
                                                      "truncated_file"};

namespace
{
constexpr size_t MAX_WARNINGS = 20;
constexpr int MAX_BEAMS = 100000;

void warn(CarmenLog& log, const std::string& msg)
{
  if (log.warnings.size() < MAX_WARNINGS)
  {
    log.warnings.push_back(msg);
  }
  else
  {
    ++log.warnings_not_kept;
  }
}

void skip(CarmenLog& log, const std::string& reason, const std::string& msg)
{
  ++log.skipped[reason];
  ++log.skipped_lines;
  warn(log, msg + "; line skipped");
}

bool samePose(const Pose2D& a, const Pose2D& b)
{
  return std::abs(a.x - b.x) < 1e-6 && std::abs(a.y - b.y) < 1e-6 && std::abs(angleDiff(a.theta, b.theta)) < 1e-6;
}

/// A number field (reader rules): decimal as strtod reads all of it, or [+-]inf / infinity / nan in any case.
bool parseNumber(const std::string& tok, double& v)
{
  std::string word = tok.substr(!tok.empty() && (tok[0] == '+' || tok[0] == '-') ? 1 : 0);
  std::transform(word.begin(), word.end(), word.begin(), [](unsigned char c) { return std::tolower(c); });
  const bool special = word == "inf" || word == "infinity" || word == "nan";
  if (tok.empty() || (!special && tok.find_first_not_of("0123456789+-.eE") != std::string::npos))
  {
    return false;
  }
  char* end = nullptr;
  v = std::strtod(tok.c_str(), &end);
  return end == tok.c_str() + tok.size();
}

/// Why a line breaks the rules, or empty when it does not.
struct LineError
{
  std::string reason, what;
  explicit operator bool() const
  {
    return !reason.empty();
  }
};

/// Field i of f as a number (finite if asked); sets err naming the field when it is not.
double field(const std::vector<std::string>& f, size_t i, const std::string& name, bool finite, LineError& err)
{
  double v = 0.0;
  if (err)
  {
    return v;
  }
  if (!parseNumber(f[i], v))
  {
    err = {"bad_number", name + " is not a number: '" + f[i] + "'"};
  }
  else if (finite && !std::isfinite(v))
  {
    err = {"non_finite", name + " is not finite: '" + f[i] + "'"};
  }
  return v;
}

std::vector<std::string> splitFields(const std::string& line)
{
  std::istringstream ss(line);
  std::vector<std::string> f;
  std::string tok;
  while (ss >> tok)
  {
    f.push_back(tok);
  }
  return f;
}

/// A FLASER line into scan (ranges, reference pose, timestamp), or the first rule it breaks.
LineError parseFlaser(const std::vector<std::string>& f, CarmenScan& scan, int& nan_ranges)
{
  if (f.size() < 2)
  {
    return {"field_count", "FLASER has no beam count"};
  }
  const std::string& count = f[1];
  if (count.empty() || count.size() > 6 || count.find_first_not_of("0123456789") != std::string::npos ||
      std::stoi(count) < 1 || std::stoi(count) > MAX_BEAMS)
  {
    return {"bad_beam_count", "FLASER beam count is not a whole number from 1 to 100000: '" + count + "'"};
  }
  const size_t n = static_cast<size_t>(std::stoi(count));
  if (f.size() != n + 11)
  {
    return {"field_count", "FLASER declares " + count + " ranges, so " + std::to_string(n + 11) + " fields, but has " +
                               std::to_string(f.size())};
  }
  LineError err;
  scan.ranges.resize(n);
  int nans = 0;
  for (size_t i = 0; i < n && !err; ++i)
  {
    const double r = field(f, 2 + i, "range " + std::to_string(i + 1), false, err);
    nans += std::isnan(r) ? 1 : 0;
    scan.ranges[i] = std::isnan(r) ? std::numeric_limits<double>::infinity() : r;
  }
  scan.reference_pose.x = field(f, n + 2, "reference x", true, err);
  scan.reference_pose.y = field(f, n + 3, "reference y", true, err);
  scan.reference_pose.theta = normalizeAngle(field(f, n + 4, "reference theta", true, err));
  field(f, n + 5, "odom_x", false, err);
  field(f, n + 6, "odom_y", false, err);
  field(f, n + 7, "odom_theta", false, err);
  scan.timestamp = field(f, n + 8, "ipc_timestamp", true, err);
  field(f, n + 10, "logger_timestamp", false, err);
  if (!err)
  {
    nan_ranges += nans;
    scan.angles = carmenBeamAngles(static_cast<int>(n));
  }
  return err;
}

LineError parseOdom(const std::vector<std::string>& f, Pose2D& p)
{
  if (f.size() != 10)
  {
    return {"field_count", "ODOM has " + std::to_string(f.size()) + " fields, 10 expected"};
  }
  LineError err;
  p.x = field(f, 1, "ODOM x", true, err);
  p.y = field(f, 2, "ODOM y", true, err);
  p.theta = field(f, 3, "ODOM theta", true, err);
  const char* names[] = {"ODOM tv", "ODOM rv", "ODOM accel", "ODOM ipc_timestamp"};
  for (size_t i = 0; i < 4; ++i)
  {
    field(f, 4 + i, names[i], false, err);
  }
  field(f, 9, "ODOM logger_timestamp", false, err);
  return err;
}

void parseLog(std::istream& in, const std::string& source_name, CarmenLog& log)
{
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
  bool saw_reset = false;      // the log has reset lines
  bool after_skipped = false;  // a FLASER was skipped since the last ODOM line: the next ODOM starts a new frame
  Pose2D carried;              // raw motion from the last scan up to a skipped one (identity without a gap)
  double last_time = -1e300;

  for (const auto& r : CARMEN_SKIP_REASONS)
  {
    log.skipped[r] = 0;
  }
  while (std::getline(in, line))
  {
    ++line_no;
    const std::string where = source_name + ":" + std::to_string(line_no) + ": ";
    if (line.empty() || line[0] == '#')
    {
      continue;
    }
    const std::vector<std::string> f = splitFields(line);
    const std::string tag = f.empty() ? "" : f[0];
    if (tag == "PARAM" && f.size() >= 2 && f[1] == "robot_frontlaser_offset")
    {
      if (f.size() < 3)
      {
        skip(log, "field_count", where + "robot_frontlaser_offset has no value");
        continue;
      }
      LineError err;
      const double v = field(f, 2, "robot_frontlaser_offset", true, err);
      if (err)
      {
        skip(log, err.reason, where + err.what);
        continue;
      }
      log.frontlaser_offset_m = v;
    }
    else if (tag == "ODOM")
    {
      Pose2D p;
      if (const LineError err = parseOdom(f, p))
      {
        skip(log, err.reason, where + err.what);
        if (expect_reset && chained_started && saw_reset)
        {
          // The reset line of the last scan: it holds that scan's corrected pose.
          anchor = last_reference;
          have_anchor = true;
          expect_reset = false;
        }
        continue;
      }
      if (after_skipped && chained_started && saw_reset && have_anchor)
      {
        // The reset line of a skipped scan: a new raw frame starts here; carry the motion up to it over the gap.
        carried = compose(carried, between(anchor, last_odom));
        anchor = p;
      }
      else if (expect_reset && chained_started && samePose(p, last_reference))
      {
        // Reset line: the raw odometry restarts from the corrected pose; it is the anchor of this interval.
        anchor = p;
        have_anchor = true;
        saw_reset = true;
      }
      after_skipped = false;
      expect_reset = false;
      last_odom = p;
      have_odom = true;
    }
    else if (tag == "FLASER")
    {
      CarmenScan scan;
      if (const LineError err = parseFlaser(f, scan, log.nan_ranges))
      {
        skip(log, err.reason, where + err.what);
        after_skipped = true;
        expect_reset = false;
        continue;
      }
      if (scan.timestamp < last_time)
      {
        ++log.time_backsteps;
        warn(log, where + "time steps backwards by " + std::to_string(last_time - scan.timestamp) + " s");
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
          chained = compose(chained, compose(carried, between(from, last_odom)));
        }
        carried = Pose2D();
        scan.odom_pose = chained;
        scan.has_odom = true;
        anchor = last_odom;  // default anchor for logs without reset lines; replaced by a reset line if one follows
        have_anchor = true;
      }
      expect_reset = true;
      after_skipped = false;
      last_reference = scan.reference_pose;
      log.scans.push_back(std::move(scan));
    }
  }
}

/// Throws when no scan was accepted, saying why when lines were skipped or the file was cut.
void requireScans(const CarmenLog& log, const std::string& source_name, const std::string& truncation = "")
{
  if (!log.scans.empty())
  {
    return;
  }
  std::string why;
  if (!truncation.empty())
  {
    why = "; " + truncation;
  }
  if (log.skipped_lines > log.skipped.at("truncated_file"))
  {
    why += "; " + carmenReadSummary(log) + (log.warnings.empty() ? "" : ", first: " + log.warnings.front());
  }
  throw std::runtime_error("carmen: no FLASER records in '" + source_name + "'" + why);
}

/// The decompressed bytes of a gzip file; error is zlib's message when the data ends early or is damaged.
std::string gunzipFile(const std::string& path, std::string& error)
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
  error = n < 0 || (err != Z_OK && err != Z_STREAM_END) ? std::string(msg && *msg ? msg : "read error") : "";
  if (error.rfind(path + ": ", 0) == 0)
  {
    error.erase(0, path.size() + 2);  // zlib puts the path in front; the caller's message names it
  }
  gzclose(f);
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
  parseLog(in, source_name, log);
  requireScans(log, source_name);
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
  if (!(magic[0] == 0x1f && magic[1] == 0x8b))
  {
    std::ifstream text(path);
    return readCarmenLog(text, path);
  }
  std::string error;
  std::string data = gunzipFile(path, error);
  CarmenLog log;
  std::string truncation;
  if (!error.empty())
  {
    // Keep the whole lines read; a cut-off last line is dropped with the rest.
    const size_t keep = data.rfind('\n') == std::string::npos ? 0 : data.rfind('\n') + 1;
    const bool cut = keep < data.size();
    data.resize(keep);
    const auto lines = std::count(data.begin(), data.end(), '\n');
    truncation = path + ": the gzip data ends early or is damaged (zlib: " + error + ") " +
                 (cut ? "in line " + std::to_string(lines + 1) + ": line " + std::to_string(lines + 1) +
                            " (cut off) and the rest of the file are lost"
                      : "after line " + std::to_string(lines) + ": the rest of the file is lost") +
                 (lines > 0 ? "; kept lines 1-" + std::to_string(lines) : "; no whole line was read");
  }
  std::istringstream ss(data);
  parseLog(ss, path, log);
  if (!error.empty())
  {
    log.truncated = true;
    ++log.skipped["truncated_file"];
    ++log.skipped_lines;
    warn(log, truncation);
  }
  requireScans(log, path, truncation);
  return log;
}

std::string carmenReadSummary(const CarmenLog& log)
{
  std::ostringstream s;
  s << "read " << log.scans.size() << " scans; skipped " << log.skipped_lines << " lines";
  const char* sep = ": ";
  for (const auto& r : CARMEN_SKIP_REASONS)
  {
    const auto it = log.skipped.find(r);
    if (it != log.skipped.end() && it->second > 0)
    {
      s << sep << r << " " << it->second;
      sep = ", ";
    }
  }
  if (log.nan_ranges > 0)
  {
    s << "; " << log.nan_ranges << " NaN ranges read as no-returns";
  }
  if (log.time_backsteps > 0)
  {
    s << "; " << log.time_backsteps << " timestamps stepped back";
  }
  if (log.warnings_not_kept > 0)
  {
    s << "; " << log.warnings_not_kept << " more warnings not shown";
  }
  return s.str();
}

std::string carmenSkippedJson(const CarmenLog& log)
{
  std::ostringstream s;
  s << "\"skipped_lines\": {";
  const char* sep = "";
  for (const auto& r : CARMEN_SKIP_REASONS)
  {
    const auto it = log.skipped.find(r);
    s << sep << "\"" << r << "\": " << (it == log.skipped.end() ? 0 : it->second);
    sep = ", ";
  }
  s << "}, \"skipped_lines_total\": " << log.skipped_lines;
  return s.str();
}
}  // namespace io
}  // namespace alandr
