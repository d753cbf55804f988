// SPDX-License-Identifier: BSD-3-Clause
// slam_bench: runs the SLAM core on every scan of a CARMEN log or a bag as fast as it can (no ROS master, no
// real-time playback), seeded by the odometry exactly as slam_node is, and prints one JSON object on its last line.
//
//   slam_bench (--carmen FILE | --bag FILE) [--param-file YAML] [--out DIR]
//
// JSON: scans, ms_per_scan_mean, ms_per_scan_p99 (filter + matching + map update: CPU time of the one thread),
// ate_rmse_m (after rigid 2-D alignment to the reference), ate_unaligned_m, rpe_trans_mean_m, rpe_rot_mean_deg (pose
// pairs ~1 m of travel apart), lost, plus diagnostic counts; for --carmen also skipped_lines (reason -> lines the
// reader skipped, include/alandr/io/carmen.h) and skipped_lines_total, with the totals on stderr. DIR gets
// trajectory.csv (scan,t,x,y,theta: base_link in map, one row per input scan in input order) and map.png (finest level;
// white free, black occupied, grey unknown, north up). The reference is a CARMEN log's corrected poses, or
// /ground_truth in a bag.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <cstdio>
#include <iostream>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "alandr/eval/trajectory_metrics.h"
#include "alandr/io/carmen.h"
#include "alandr/slam/hector_slam.h"
#include "alandr/slam/logged_scan.h"
#include "alandr/slam/slam_params_io.h"
#include "bench_common.h"

#ifdef ALANDR_SLAM_BENCH_ROSBAG
#include "alandr/nodes/bag_scans.h"
#endif

using alandr::Pose2D;
namespace slam = alandr::slam;

namespace
{
using slam::LoggedScan;

int usage(const char* msg)
{
  std::cerr << "slam_bench: " << msg
            << "\nusage: slam_bench (--carmen FILE | --bag FILE) [--param-file YAML] [--out DIR]" << std::endl;
  return 2;
}

std::vector<LoggedScan> loadCarmen(const std::string& path, std::string& skipped_json)
{
  const auto log = alandr::io::readCarmenLogFile(path);
  for (const auto& w : log.warnings)
  {
    std::cerr << "slam_bench: " << w << std::endl;
  }
  std::cerr << "slam_bench: " << path << ": " << alandr::io::carmenReadSummary(log) << std::endl;
  skipped_json = alandr::io::carmenSkippedJson(log);
  std::vector<LoggedScan> out;
  out.reserve(log.scans.size());
  for (const auto& s : log.scans)
  {
    LoggedScan b;
    b.stamp = s.timestamp;
    b.raw.angles = s.angles;
    b.raw.ranges.assign(s.ranges.begin(), s.ranges.end());
    b.raw.range_min = 0.0;
    b.raw.range_max = alandr::io::CARMEN_NO_RETURN_RANGE - 1e-3;
    b.laser_in_base = Pose2D(log.frontlaser_offset_m, 0.0, 0.0);
    b.has_odom = s.has_odom;
    b.odom = s.odom_pose;
    b.has_reference = true;
    b.reference = s.reference_pose;
    out.push_back(std::move(b));
  }
  return out;
}

#ifdef ALANDR_SLAM_BENCH_ROSBAG
std::vector<LoggedScan> loadBag(const std::string& path, const std::map<std::string, std::string>& extra)
{
  alandr::nodes::BagScanOptions opt;
  auto get = [&extra](const char* k, std::string& v)
  {
    const auto it = extra.find(k);
    if (it != extra.end())
    {
      v = it->second;
    }
  };
  get("base_frame", opt.base_frame);
  get("odom_frame", opt.odom_frame);
  get("scan_topic", opt.scan_topic);
  auto scans = alandr::nodes::readBagScans(path, opt);
  for (const auto& w : scans.warnings)
  {
    std::cerr << "slam_bench: " << w << std::endl;
  }
  return std::move(scans.scans);
}
#endif

void writeMapPng(const slam::HectorSlam& s, const std::string& file)
{
  const auto& g = s.map().finest();
  const int w = g.limits().sizeX(), h = g.limits().sizeY();
  cv::Mat img(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y)
  {
    for (int x = 0; x < w; ++x)
    {
      unsigned char v = 205;
      if (g.isKnown(x, y))
      {
        v = g.probability(x, y) > 0.5f ? 0 : 254;
      }
      img.at<unsigned char>(h - 1 - y, x) = v;
    }
  }
  cv::imwrite(file, img);
}

std::string jsonNumber(double v)
{
  if (!std::isfinite(v))
  {
    return "null";
  }
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}
}  // namespace

int main(int argc, char** argv)
{
  std::string carmen, bag, param_file, out_dir;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    auto next = [&](std::string& dst)
    {
      if (i + 1 >= argc)
      {
        return false;
      }
      dst = argv[++i];
      return true;
    };
    bool ok = true;
    if (a == "--carmen")
      ok = next(carmen);
    else if (a == "--bag")
      ok = next(bag);
    else if (a == "--param-file")
      ok = next(param_file);
    else if (a == "--out")
      ok = next(out_dir);
    else if (a == "-h" || a == "--help")
      return usage("help");
    else
      return usage(("unknown argument '" + a + "'").c_str());
    if (!ok)
    {
      return usage(("missing value after " + a).c_str());
    }
  }
  if (carmen.empty() == bag.empty())
  {
    return usage("give exactly one of --carmen FILE or --bag FILE");
  }
  try
  {
    slam::SlamParams params;
    std::map<std::string, std::string> extra;
#ifdef ALANDR_SLAM_NODE_CONFIG
    if (param_file.empty() && !bag.empty())
    {
      // A bag is replayed as slam_node runs on it: with the node's configuration (launch/slam.launch loads it).
      param_file = ALANDR_SLAM_NODE_CONFIG;
      std::cerr << "slam_bench: --bag without --param-file: using slam_node's " << param_file << std::endl;
    }
#endif
    if (!param_file.empty())
    {
      std::vector<std::string> ignored;
      params = slam::loadSlamParams(param_file, params, &ignored);
      const auto all = slam::readFlatYaml(param_file);
      for (const auto& k : ignored)
      {
        extra[k] = all.at(k);
      }
    }
    std::vector<LoggedScan> scans;
    std::string skipped_json;  // a CARMEN log's skipped lines by reason
    if (!carmen.empty())
    {
      scans = loadCarmen(carmen, skipped_json);
    }
    else
    {
#ifdef ALANDR_SLAM_BENCH_ROSBAG
      scans = loadBag(bag, extra);
#else
      throw std::runtime_error("this slam_bench was built without rosbag support");
#endif
    }
    if (scans.empty())
    {
      throw std::runtime_error("no scans in the input");
    }
    slam::HectorSlam s(params);
    const slam::ScanFilterParams fp = slam::scanFilterParams(params);
    std::vector<Pose2D> est, ref;
    std::vector<double> ms;
    est.reserve(scans.size());
    int rejected = 0, skipped = 0, resets = 0, grown = 0, updates = 0;
    bool all_ref = true;
    for (const auto& b : scans)
    {
      const double t0 = alandr::tools::threadCpuSeconds();
      slam::FilteredScan f = slam::filterScan(b.raw, b.laser_in_base, fp);
      slam::ScanInput in;
      in.stamp = b.stamp;
      in.laser_in_base = b.laser_in_base;
      in.has_odom = b.has_odom;
      in.odom_pose = b.odom;
      if (f.ok)
      {
        in.points_base = std::move(f.points_base);  // no copy inside the timed region
      }
      const slam::SlamUpdateResult r = s.update(in);
      ms.push_back(1e3 * (alandr::tools::threadCpuSeconds() - t0));
      est.push_back(r.pose);
      ref.push_back(b.reference);
      all_ref = all_ref && b.has_reference;
      rejected += r.status == slam::UpdateStatus::REJECTED_MATCH;
      skipped += r.status == slam::UpdateStatus::TOO_FEW_POINTS;
      resets += r.status == slam::UpdateStatus::RESET_TIME_JUMP;
      grown += r.extent.grown;
      updates += r.map_updated;
    }
    std::vector<double> sorted = ms;
    std::sort(sorted.begin(), sorted.end());
    const double mean = std::accumulate(ms.begin(), ms.end(), 0.0) / static_cast<double>(ms.size());
    const double p99 =
        sorted[std::min(sorted.size() - 1, static_cast<size_t>(0.99 * static_cast<double>(sorted.size())))];
    alandr::eval::TrajectoryErrors m;
    if (all_ref)
    {
      m = alandr::eval::evaluateTrajectory(est, ref);
    }
    if (!out_dir.empty())
    {
      std::vector<double> stamps;
      for (const auto& b : scans)
      {
        stamps.push_back(b.stamp);
      }
      alandr::tools::writeTrajectoryCsv(out_dir, stamps, est);
      writeMapPng(s, out_dir + "/map.png");
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::cout << "{\"scans\": " << scans.size() << ", \"ms_per_scan_mean\": " << jsonNumber(mean)
              << ", \"ms_per_scan_p99\": " << jsonNumber(p99)
              << ", \"ate_rmse_m\": " << jsonNumber(all_ref ? m.ate_rmse_m : nan)
              << ", \"ate_unaligned_m\": " << jsonNumber(all_ref ? m.ate_unaligned_rmse_m : nan)
              << ", \"rpe_trans_mean_m\": " << jsonNumber(all_ref ? m.rpe_trans_mean_m : nan)
              << ", \"rpe_trans_std_m\": " << jsonNumber(all_ref ? m.rpe_trans_std_m : nan)
              << ", \"rpe_rot_mean_deg\": " << jsonNumber(all_ref ? m.rpe_rot_mean_deg : nan)
              << ", \"rpe_rot_std_deg\": " << jsonNumber(all_ref ? m.rpe_rot_std_deg : nan)
              << ", \"lost\": " << (all_ref ? (m.lost ? "true" : "false") : "null")
              << ", \"off_pairs\": " << m.off_pairs << ", \"rejected_matches\": " << rejected
              << ", \"too_few_points\": " << skipped << ", \"resets\": " << resets << ", \"map_updates\": " << updates
              << ", \"map_grown\": " << grown << (skipped_json.empty() ? "" : ", " + skipped_json) << "}" << std::endl;
  }
  catch (const std::exception& e)
  {
    std::cerr << "slam_bench: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
