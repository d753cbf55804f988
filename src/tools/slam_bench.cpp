// SPDX-License-Identifier: BSD-3-Clause
// slam_bench: runs the SLAM core on every scan of a CARMEN log or a bag as fast as it can (no ROS master, no
// real-time playback), seeded by the odometry exactly as slam_node is, and prints one JSON object on its last line.
//
//   slam_bench (--carmen FILE | --bag FILE) [--param-file YAML] [--out DIR] [--map-every N]
//              [--reference-point base|laser]
//
// It runs GraphSlam (include/alandr/slam/graph_slam.h): with submap_scans 0 (the default) that is the Hector-style
// front end alone; with submaps the back end closes loops in the same thread and is waited for at the end.
// JSON: scans, ms_per_scan_mean, ms_per_scan_median, ms_per_scan_p99, ms_per_scan_max (the scan's path in the front
// end: filter + matching + map update, CPU time of the one thread, the back end's share taken out; with
// map_update_thread the map update is that thread's, map_update_thread_cpu_ms_total, and front_end_cpu_ms_per_scan is
// the two together), ate_rmse_m (final trajectory, after rigid 2-D alignment to the reference), ate_online_rmse_m
// (the pose as given out at each scan), ate_unaligned_m,
// estimate_scale (the final trajectory's size against the reference's), rpe_trans_mean_m, rpe_rot_mean_deg (pose
// pairs ~1 m of travel apart), lost, the back end's submaps, graph_nodes, loop_searches, loop_searches_skipped,
// loop_candidates_scored (the searches' work, which the host's speed does not change), loop_closures,
// rejected_closures, optimisations, backend_cpu_ms_total, cpu_ms_per_scan_total (getrusage: every thread, reading
// excluded), plus diagnostic counts; for --carmen also skipped_lines (reason -> lines the reader skipped,
// include/alandr/io/carmen.h) and skipped_lines_total, with the totals on stderr. DIR gets trajectory.csv
// (scan,t,x,y,theta: base_link in map, final poses, one row per input scan in input order), trajectory_online.csv (the
// same columns, the pose as given out at each scan) and map.png (the submaps composed at their final poses, finest
// resolution; white free, black occupied, grey unknown, north up). The reference is a CARMEN log's corrected poses, or
// /ground_truth in a bag. --map-every N composes the map (as slam_node does for /map) after every N-th scan, outside
// the front end's time, and adds map_compositions, map_placements (GraphSlamStats) and map_compose_ms_mean / _max /
// _last (thread CPU per composition). --reference-point laser compares the laser's poses (base pose and the scan's
// laser offset) with the reference instead of base_link's, for logs whose reference is the laser's pose; the JSON's
// reference_point says which was compared, and trajectory.csv stays base_link's.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <cstdio>
#include <iostream>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <sys/resource.h>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "alandr/eval/trajectory_metrics.h"
#include "alandr/io/carmen.h"
#include "alandr/slam/graph_slam.h"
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
            << "\nusage: slam_bench (--carmen FILE | --bag FILE) [--param-file YAML] [--out DIR] [--map-every N]"
               " [--reference-point base|laser]"
            << std::endl;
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

void writeMapPng(const slam::GraphSlam& s, const std::string& file)
{
  alandr::grid::MapLimits limits;
  std::vector<float> logodds;
  s.composeMap(limits, logodds);
  const int w = limits.sizeX(), h = limits.sizeY();
  cv::Mat img(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y)
  {
    for (int x = 0; x < w; ++x)
    {
      const float l = logodds[static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x)];
      img.at<unsigned char>(h - 1 - y, x) = l == 0.0f ? 205 : l > 0.0f ? 0 : 254;
    }
  }
  cv::imwrite(file, img);
}

/// CPU time of the whole process, every thread (getrusage).
double processCpuSeconds()
{
  rusage u;
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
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
  std::string carmen, bag, param_file, out_dir, map_every_arg, reference_point = "base";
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
    else if (a == "--map-every")
      ok = next(map_every_arg);
    else if (a == "--reference-point")
      ok = next(reference_point);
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
  if (reference_point != "base" && reference_point != "laser")
  {
    return usage(("--reference-point takes base or laser, not '" + reference_point + "'").c_str());
  }
  int map_every = 0;
  if (!map_every_arg.empty())
  {
    size_t used = 0;
    try
    {
      map_every = std::stoi(map_every_arg, &used);
    }
    catch (const std::exception&)
    {
    }
    if (used != map_every_arg.size() || map_every <= 0)
    {
      return usage(("--map-every takes a positive number of scans, not '" + map_every_arg + "'").c_str());
    }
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
    slam::GraphSlam s(params);
    const slam::ScanFilterParams fp = slam::scanFilterParams(params);
    std::vector<Pose2D> online, ref;
    std::vector<double> ms, compose_ms;
    alandr::grid::MapLimits map_limits;
    std::vector<float> map_logodds;
    online.reserve(scans.size());
    int rejected = 0, skipped = 0, resets = 0, updates = 0;
    bool all_ref = true;
    const double cpu0 = processCpuSeconds();
    for (const auto& b : scans)
    {
      const double t0 = alandr::tools::threadCpuSeconds();
      const double backend0 = s.stats().backend_cpu_ms_total;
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
      const slam::GraphSlamUpdate u = s.update(in);
      // The front end's time: the back end's (loop search, optimisation) is reported on its own.
      ms.push_back(1e3 * (alandr::tools::threadCpuSeconds() - t0) - (s.stats().backend_cpu_ms_total - backend0));
      const slam::SlamUpdateResult& r = u.front_end;
      online.push_back(u.pose);
      ref.push_back(b.reference);
      all_ref = all_ref && b.has_reference;
      rejected += r.status == slam::UpdateStatus::REJECTED_MATCH;
      skipped += r.status == slam::UpdateStatus::TOO_FEW_POINTS;
      resets += r.status == slam::UpdateStatus::RESET_TIME_JUMP;
      updates += r.map_updated;
      if (map_every > 0 && ms.size() % static_cast<size_t>(map_every) == 0)
      {
        const double c0 = alandr::tools::threadCpuSeconds();
        s.composeMap(map_limits, map_logodds);
        compose_ms.push_back(1e3 * (alandr::tools::threadCpuSeconds() - c0));
      }
    }
    s.finish();
    const double update_thread_ms = s.frontEnd().mapUpdateThreadCpuMs();
    const double cpu_ms_total = 1e3 * (processCpuSeconds() - cpu0);
    const std::vector<Pose2D> est = s.trajectory();
    std::vector<double> sorted = ms;
    std::sort(sorted.begin(), sorted.end());
    const double mean = std::accumulate(ms.begin(), ms.end(), 0.0) / static_cast<double>(ms.size());
    auto quantile = [&sorted](double q)
    { return sorted[std::min(sorted.size() - 1, static_cast<size_t>(q * static_cast<double>(sorted.size())))]; };
    alandr::eval::TrajectoryErrors m, m_online;
    if (all_ref)
    {
      // The poses of the point the reference gives: base_link's, or the laser's at its offset on the base.
      auto evaluated = [&](std::vector<Pose2D> at)
      {
        if (reference_point == "laser")
        {
          for (size_t k = 0; k < at.size(); ++k)
          {
            at[k] = alandr::compose(at[k], scans[k].laser_in_base);
          }
        }
        return alandr::eval::evaluateTrajectory(at, ref);
      };
      m = evaluated(est);
      m_online = evaluated(online);
    }
    const slam::GraphSlamStats g = s.stats();
    if (!out_dir.empty())
    {
      std::vector<double> stamps;
      for (const auto& b : scans)
      {
        stamps.push_back(b.stamp);
      }
      alandr::tools::writeTrajectoryCsv(out_dir, stamps, est);
      alandr::tools::writeTrajectoryCsv(out_dir, stamps, online, "trajectory_online.csv");
      writeMapPng(s, out_dir + "/map.png");
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::ostringstream compose_json;
    if (map_every > 0)
    {
      const double n = static_cast<double>(std::max<size_t>(compose_ms.size(), 1));
      compose_json << ", \"map_compositions\": " << compose_ms.size() << ", \"map_placements\": " << g.map_placements
                   << ", \"map_compose_ms_mean\": "
                   << jsonNumber(std::accumulate(compose_ms.begin(), compose_ms.end(), 0.0) / n)
                   << ", \"map_compose_ms_max\": "
                   << jsonNumber(compose_ms.empty() ? 0.0 : *std::max_element(compose_ms.begin(), compose_ms.end()))
                   << ", \"map_compose_ms_last\": " << jsonNumber(compose_ms.empty() ? 0.0 : compose_ms.back());
    }
    std::cout << "{\"scans\": " << scans.size() << ", \"ms_per_scan_mean\": " << jsonNumber(mean)
              << ", \"ms_per_scan_median\": " << jsonNumber(quantile(0.5))
              << ", \"ms_per_scan_p99\": " << jsonNumber(quantile(0.99))
              << ", \"ms_per_scan_max\": " << jsonNumber(sorted.back())
              << ", \"ate_rmse_m\": " << jsonNumber(all_ref ? m.ate_rmse_m : nan)
              << ", \"ate_online_rmse_m\": " << jsonNumber(all_ref ? m_online.ate_rmse_m : nan)
              << ", \"ate_unaligned_m\": " << jsonNumber(all_ref ? m.ate_unaligned_rmse_m : nan)
              << ", \"estimate_scale\": " << jsonNumber(all_ref ? m.estimate_scale : nan)
              << ", \"rpe_trans_mean_m\": " << jsonNumber(all_ref ? m.rpe_trans_mean_m : nan)
              << ", \"rpe_trans_std_m\": " << jsonNumber(all_ref ? m.rpe_trans_std_m : nan)
              << ", \"rpe_rot_mean_deg\": " << jsonNumber(all_ref ? m.rpe_rot_mean_deg : nan)
              << ", \"rpe_rot_std_deg\": " << jsonNumber(all_ref ? m.rpe_rot_std_deg : nan)
              << ", \"lost\": " << (all_ref ? (m.lost ? "true" : "false") : "null") << ", \"reference_point\": \""
              << reference_point << "\""
              << ", \"off_pairs\": " << m.off_pairs << ", \"rejected_matches\": " << rejected
              << ", \"too_few_points\": " << skipped << ", \"resets\": " << resets << ", \"map_updates\": " << updates
              << ", \"map_grown\": " << s.frontEnd().mapGrowths() << ", \"submaps\": " << g.submaps
              << ", \"graph_nodes\": " << g.nodes << ", \"loop_searches\": " << g.loop_searches
              << ", \"loop_searches_skipped\": " << g.loop_searches_skipped
              << ", \"loop_candidates_scored\": " << g.loop_candidates_scored
              << ", \"loop_closures\": " << g.loop_closures << ", \"rejected_closures\": " << g.rejected_closures
              << ", \"optimisations\": " << g.optimisations
              << ", \"loop_window_max_m\": " << jsonNumber(g.loop_window_max_m)
              << ", \"backend_cpu_ms_total\": " << jsonNumber(g.backend_cpu_ms_total)
              << ", \"cpu_ms_per_scan_total\": " << jsonNumber(cpu_ms_total / static_cast<double>(scans.size()))
              << ", \"map_update_thread_cpu_ms_total\": " << jsonNumber(update_thread_ms)
              << ", \"front_end_cpu_ms_per_scan\": "
              << jsonNumber(mean + update_thread_ms / static_cast<double>(scans.size())) << compose_json.str()
              << (skipped_json.empty() ? "" : ", " + skipped_json) << "}" << std::endl;
  }
  catch (const std::exception& e)
  {
    std::cerr << "slam_bench: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
