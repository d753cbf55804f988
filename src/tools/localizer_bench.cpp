// SPDX-License-Identifier: BSD-3-Clause
// localizer_bench: runs the AMCL-like localiser on a CARMEN log against a reference map, ROS-free.
//
//   localizer_bench --carmen FILE.log[.gz] [--out DIR] [--seed N | --seeds A..B] [--pad-map M] [--set NAME=VALUE ...]
//
// Steps: (1) read the log (chained wheel odometry, corrected poses as reference only); (2) build the reference map
// by ray casting every scan at its corrected pose into a 0.05 m grid (reference_map.h); (3) start the filter at the
// first corrected pose and feed every scan with its chained odometry pose; (4) compare the map -> base_link pose at
// every scan with the corrected pose. The last stdout line is one JSON object: updates, ate_rmse_m (unaligned: the map
// is the reference frame), max_error_m, lost_fraction (scans more than 1 m off), ms_per_update_mean (thread CPU time
// of processScan() for the scans that updated the filter, so other load on the machine does not count),
// particles_mean, skipped_lines (reason -> lines the reader skipped, include/alandr/io/carmen.h), skipped_lines_total,
// and more. --set overrides a LocalizerParams field by its amcl name (e.g. --set min_particles=500).
// --out DIR writes DIR/trajectory.csv (scan,t,x,y,theta) and the reference map DIR/reference_map.{yaml,pgm}.
// --seeds A..B runs seeds A to B on the same log and map: one JSON line per seed (as a --seed run prints it), then a
// last line {"log", "seeds": [A..B], "per_seed": [{seed, ate_rmse_m, max_error_m, lost_fraction,
// ms_per_update_mean}], "worst": {each of those four: its maximum over the seeds, and <name>_seed: the seed}};
// with --out, each seed's trajectory goes to DIR/seed_N/trajectory.csv. --pad-map M grows the reference map by M
// metres of unknown cells on every side (the same log on a bigger map: us_per_particle_mean should not grow).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <utility>
#include <vector>

#include "alandr/eval/trajectory_metrics.h"
#include "alandr/io/carmen.h"
#include "alandr/localization/localizer.h"
#include "alandr/localization/reference_map.h"
#include "alandr/localization/real_log_params.h"
#include "alandr/maps/map_file.h"
#include "bench_common.h"

namespace
{
using alandr::Pose2D;
using alandr::localization::LocalizerParams;

constexpr double LOST_DISTANCE_M = 1.0;

/// Sets one field by its amcl name; returns false for an unknown name or a malformed value.
bool setParam(LocalizerParams& p, const std::string& name, const std::string& value)
{
  char* end = nullptr;
  const double v = std::strtod(value.c_str(), &end);
  const bool numeric = end != value.c_str() && *end == '\0';
  std::map<std::string, double*> doubles = {
      {"kld_err", &p.kld_err},
      {"kld_z", &p.kld_z},
      {"update_min_d", &p.update_min_d},
      {"update_min_a", &p.update_min_a},
      {"recovery_alpha_slow", &p.recovery_alpha_slow},
      {"recovery_alpha_fast", &p.recovery_alpha_fast},
      {"recovery_min_fraction", &p.recovery_min_fraction},
      {"laser_z_hit", &p.laser_z_hit},
      {"laser_z_rand", &p.laser_z_rand},
      {"laser_sigma_hit", &p.laser_sigma_hit},
      {"laser_likelihood_max_dist", &p.laser_likelihood_max_dist},
      {"laser_min_range", &p.laser_min_range},
      {"laser_max_range", &p.laser_max_range},
      {"laser_sigma_hit_max", &p.laser_sigma_hit_max},
      {"laser_outlier_drop", &p.laser_outlier_drop},
      {"resample_min_ess", &p.resample_min_ess},
      {"odom_alpha1", &p.odom_alpha1},
      {"odom_alpha2", &p.odom_alpha2},
      {"odom_alpha3", &p.odom_alpha3},
      {"odom_alpha4", &p.odom_alpha4},
      {"odom_outlier_fraction", &p.odom_outlier_fraction},
      {"odom_outlier_radius_gain", &p.odom_outlier_radius_gain},
  };
  std::map<std::string, int*> ints = {
      {"min_particles", &p.min_particles},
      {"max_particles", &p.max_particles},
      {"resample_interval", &p.resample_interval},
      {"laser_max_beams", &p.laser_max_beams},
      {"laser_outlier_max_scans", &p.laser_outlier_max_scans},
  };
  if (name == "laser_model_type")
  {
    p.laser_model_type = value;
    return true;
  }
  if (name == "laser_likelihood_interpolate" && (value == "true" || value == "false"))
  {
    p.laser_likelihood_interpolate = value == "true";
    return true;
  }
  if (doubles.count(name) && numeric)
  {
    *doubles[name] = v;
    return true;
  }
  if (ints.count(name) && numeric && v == std::floor(v))
  {
    *ints[name] = static_cast<int>(v);
    return true;
  }
  return false;
}

int usage(const std::string& error)
{
  std::cerr << "localizer_bench: " << error << "\n"
            << "usage: localizer_bench --carmen FILE.log[.gz] [--out DIR] [--seed N | --seeds A..B] [--pad-map M] "
               "[--set NAME=VALUE ...]\n";
  return 2;
}

/// Parses "A..B" (whole numbers, A <= B, at most 1000 seeds) into `seeds`; false when malformed.
bool parseSeedRange(const std::string& text, std::vector<unsigned>& seeds)
{
  const size_t dots = text.find("..");
  if (dots == std::string::npos || dots == 0 || dots + 2 >= text.size())
  {
    return false;
  }
  const std::string a_text = text.substr(0, dots), b_text = text.substr(dots + 2);
  auto whole = [](const std::string& t, unsigned long& v)
  {
    if (t.find_first_not_of("0123456789") != std::string::npos || t.size() > 9)
    {
      return false;
    }
    v = std::strtoul(t.c_str(), nullptr, 10);
    return true;
  };
  unsigned long a = 0, b = 0;
  if (!whole(a_text, a) || !whole(b_text, b) || b < a || b - a >= 1000)
  {
    return false;
  }
  seeds.clear();
  for (unsigned long v = a; v <= b; ++v)
  {
    seeds.push_back(static_cast<unsigned>(v));
  }
  return true;
}

/// `map` grown by `pad_m` metres of unknown cells on every side; the map frame stays where it was.
alandr::maps::OccupancyMap padded(const alandr::maps::OccupancyMap& map, double pad_m)
{
  const int pad = static_cast<int>(std::lround(pad_m / map.resolution));
  alandr::maps::OccupancyMap out = map;
  out.width = map.width + 2 * pad;
  out.height = map.height + 2 * pad;
  out.origin = compose(map.origin, Pose2D(-pad * map.resolution, -pad * map.resolution, 0.0));
  out.data.assign(static_cast<size_t>(out.width) * out.height, -1);
  for (int cy = 0; cy < map.height; ++cy)
  {
    std::copy_n(map.data.begin() + static_cast<std::ptrdiff_t>(cy) * map.width, map.width,
                out.data.begin() + (static_cast<std::ptrdiff_t>(cy) + pad) * out.width + pad);
  }
  return out;
}

/// The figures of one run (one seed).
struct RunResult
{
  unsigned seed = 0;
  int updates = 0, rejected = 0, recovery_updates = 0, outlier_scans = 0;
  std::vector<double> fit_drop;  ///< reference_fit - best_fit per update
  double fit_drop_p99 = 0.0, fit_drop_max = 0.0;
  long random_particles = 0;
  double ate_rmse_m = 0.0, ate_aligned_rmse_m = 0.0, median_error_m = 0.0, max_error_m = 0.0;
  double heading_rmse_deg = 0.0, lost_fraction = 0.0, ms_per_update_mean = 0.0, particles_mean = 0.0, wall_s = 0.0;
  double us_per_particle_mean = 0.0;  ///< thread CPU of the updates over the particles they moved and weighed
  std::vector<Pose2D> estimate;
  std::vector<double> stamps;
};

/// Runs the filter over the log from the first corrected pose (sigma 5 cm, 0.02 rad) with `seed`.
RunResult runSeed(const alandr::io::CarmenLog& log, const alandr::maps::OccupancyMap& map,
                  const LocalizerParams& params, const Pose2D& laser_in_base, unsigned seed)
{
  const double initial_sigma_xy = 0.05, initial_sigma_theta = 0.02;
  alandr::localization::Localizer localizer(map, params, std::mt19937(seed));
  localizer.setLaserPose(laser_in_base);
  Eigen::Matrix3d cov = Eigen::Vector3d(initial_sigma_xy * initial_sigma_xy, initial_sigma_xy * initial_sigma_xy,
                                        initial_sigma_theta * initial_sigma_theta)
                            .asDiagonal();
  localizer.setInitialPose(log.scans.front().reference_pose, cov);

  RunResult r;
  r.seed = seed;
  std::vector<Pose2D> reference;
  std::vector<double> errors;
  int lost = 0;
  double cpu_total = 0.0, particles_total = 0.0;
  const auto wall_start = std::chrono::steady_clock::now();
  for (const auto& s : log.scans)
  {
    alandr::localization::RangeScan scan;
    scan.stamp = s.timestamp;
    scan.ranges = s.ranges;
    scan.angles = s.angles;
    scan.range_min = 0.0;
    scan.range_max = alandr::io::CARMEN_NO_RETURN_RANGE;
    const Pose2D odom = s.has_odom ? s.odom_pose : Pose2D();
    const double t0 = alandr::tools::threadCpuSeconds();
    const alandr::localization::ScanOutcome outcome = localizer.processScan(scan, odom);
    const double dt = alandr::tools::threadCpuSeconds() - t0;
    if (outcome.status == alandr::localization::ScanOutcome::Status::UPDATED)
    {
      ++r.updates;
      cpu_total += dt;
      particles_total += outcome.particles;
      r.recovery_updates += outcome.random_particles > 0 ? 1 : 0;
      r.random_particles += outcome.random_particles;
      r.outlier_scans += outcome.outlier_scan ? 1 : 0;
      if (outcome.reference_fit != 0.0)
      {
        r.fit_drop.push_back(outcome.reference_fit - outcome.best_fit);
      }
    }
    else if (outcome.status == alandr::localization::ScanOutcome::Status::REJECTED)
    {
      ++r.rejected;
    }
    r.estimate.push_back(outcome.pose);
    reference.push_back(s.reference_pose);
    r.stamps.push_back(s.timestamp);
    const double e = std::hypot(outcome.pose.x - s.reference_pose.x, outcome.pose.y - s.reference_pose.y);
    errors.push_back(e);
    lost += e > LOST_DISTANCE_M ? 1 : 0;
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  const alandr::eval::TrajectoryErrors metrics = alandr::eval::evaluateTrajectory(r.estimate, reference);
  double heading_sq = 0.0;
  for (size_t i = 0; i < r.estimate.size(); ++i)
  {
    const double d = alandr::angleDiff(r.estimate[i].theta, reference[i].theta);
    heading_sq += d * d;
  }
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  r.ate_rmse_m = metrics.ate_unaligned_rmse_m;
  r.ate_aligned_rmse_m = metrics.ate_rmse_m;
  r.median_error_m = sorted[sorted.size() / 2];
  r.max_error_m = sorted.back();
  r.heading_rmse_deg = alandr::rad2deg(std::sqrt(heading_sq / r.estimate.size()));
  r.lost_fraction = static_cast<double>(lost) / r.estimate.size();
  r.ms_per_update_mean = r.updates ? 1e3 * cpu_total / r.updates : 0.0;
  r.particles_mean = r.updates ? particles_total / r.updates : 0.0;
  r.us_per_particle_mean = particles_total > 0.0 ? 1e6 * cpu_total / particles_total : 0.0;
  std::sort(r.fit_drop.begin(), r.fit_drop.end());
  r.fit_drop_p99 = r.fit_drop.empty() ? 0.0 : r.fit_drop[r.fit_drop.size() * 99 / 100];
  r.fit_drop_max = r.fit_drop.empty() ? 0.0 : r.fit_drop.back();
  return r;
}

/// The JSON line of one run.
std::string runJson(const std::string& carmen_path, const alandr::io::CarmenLog& log,
                    const alandr::maps::OccupancyMap& map, const LocalizerParams& params, const RunResult& r)
{
  std::ostringstream json;
  json << std::setprecision(6);
  json << "{\"log\": \"" << carmen_path << "\", \"scans\": " << log.scans.size() << ", \"updates\": " << r.updates
       << ", \"rejected\": " << r.rejected << ", \"ate_rmse_m\": " << r.ate_rmse_m
       << ", \"ate_aligned_rmse_m\": " << r.ate_aligned_rmse_m << ", \"median_error_m\": " << r.median_error_m
       << ", \"max_error_m\": " << r.max_error_m << ", \"heading_rmse_deg\": " << r.heading_rmse_deg
       << ", \"lost_fraction\": " << r.lost_fraction << ", \"ms_per_update_mean\": " << r.ms_per_update_mean
       << ", \"particles_mean\": " << r.particles_mean << ", \"us_per_particle_mean\": " << r.us_per_particle_mean
       << ", \"recovery_updates\": " << r.recovery_updates << ", \"random_particles_total\": " << r.random_particles
       << ", \"outlier_scans\": " << r.outlier_scans << ", \"fit_drop_p99\": " << r.fit_drop_p99
       << ", \"fit_drop_max\": " << r.fit_drop_max << ", \"wall_s\": " << r.wall_s << ", \"map_cells\": [" << map.width
       << ", " << map.height << "], \"seed\": " << r.seed << ", \"laser_model_type\": \"" << params.laser_model_type
       << "\", \"min_particles\": " << params.min_particles << ", \"max_particles\": " << params.max_particles
       << ", \"laser_max_beams\": " << params.laser_max_beams << ", \"laser_sigma_hit\": " << params.laser_sigma_hit
       << ", " << alandr::io::carmenSkippedJson(log) << "}";
  return json.str();
}

/// The summary line of a --seeds run: each seed's four headline figures and the worst of each with its seed.
std::string seedsJson(const std::string& carmen_path, const std::vector<RunResult>& runs)
{
  using Figure = double RunResult::*;
  const std::vector<std::pair<std::string, Figure>> figures = {{"ate_rmse_m", &RunResult::ate_rmse_m},
                                                               {"max_error_m", &RunResult::max_error_m},
                                                               {"lost_fraction", &RunResult::lost_fraction},
                                                               {"ms_per_update_mean", &RunResult::ms_per_update_mean}};
  std::ostringstream json;
  json << std::setprecision(6);
  json << "{\"log\": \"" << carmen_path << "\", \"seeds\": [";
  for (size_t i = 0; i < runs.size(); ++i)
  {
    json << (i ? ", " : "") << runs[i].seed;
  }
  json << "], \"per_seed\": [";
  for (size_t i = 0; i < runs.size(); ++i)
  {
    json << (i ? ", " : "") << "{\"seed\": " << runs[i].seed;
    for (const auto& f : figures)
    {
      json << ", \"" << f.first << "\": " << runs[i].*f.second;
    }
    json << "}";
  }
  json << "], \"worst\": {";
  for (size_t k = 0; k < figures.size(); ++k)
  {
    size_t worst = 0;
    for (size_t i = 1; i < runs.size(); ++i)
    {
      worst = runs[i].*figures[k].second > runs[worst].*figures[k].second ? i : worst;
    }
    json << (k ? ", " : "") << "\"" << figures[k].first << "\": " << runs[worst].*figures[k].second << ", \""
         << figures[k].first << "_seed\": " << runs[worst].seed;
  }
  json << "}}";
  return json.str();
}
}  // namespace

int main(int argc, char** argv)
{
  std::string carmen_path, out_dir;
  double pad_m = 0.0;
  std::vector<unsigned> seeds = {42};
  bool seed_given = false, seeds_given = false;
  LocalizerParams params = alandr::localization::realLogParams();
  for (int i = 1; i < argc; ++i)
  {
    const std::string arg = argv[i];
    auto next = [&](std::string& dst)
    {
      if (i + 1 >= argc)
      {
        return false;
      }
      dst = argv[++i];
      return true;
    };
    std::string value;
    if (arg == "--carmen" && next(value))
    {
      carmen_path = value;
    }
    else if (arg == "--out" && next(value))
    {
      out_dir = value;
    }
    else if (arg == "--seed" && next(value))
    {
      seeds = {static_cast<unsigned>(std::strtoul(value.c_str(), nullptr, 10))};
      seed_given = true;
    }
    else if (arg == "--seeds" && next(value))
    {
      if (!parseSeedRange(value, seeds))
      {
        return usage("bad --seeds '" + value + "' (A..B with whole numbers A <= B, at most 1000 seeds)");
      }
      seeds_given = true;
    }
    else if (arg == "--pad-map" && next(value))
    {
      char* end = nullptr;
      pad_m = std::strtod(value.c_str(), &end);
      if (end == value.c_str() || *end != '\0' || !(pad_m >= 0.0) || pad_m > 1000.0)
      {
        return usage("bad --pad-map '" + value + "' (metres, 0 to 1000)");
      }
    }
    else if (arg == "--set" && next(value))
    {
      const size_t eq = value.find('=');
      if (eq == std::string::npos || !setParam(params, value.substr(0, eq), value.substr(eq + 1)))
      {
        return usage("bad --set '" + value + "' (NAME=VALUE with an amcl parameter name)");
      }
    }
    else if (arg == "-h" || arg == "--help")
    {
      return usage("help");
    }
    else
    {
      return usage("unknown or incomplete argument '" + arg + "'");
    }
  }
  if (carmen_path.empty())
  {
    return usage("--carmen FILE is required");
  }
  if (seed_given && seeds_given)
  {
    return usage("give --seed N or --seeds A..B, not both");
  }

  try
  {
    const alandr::io::CarmenLog log = alandr::io::readCarmenLogFile(carmen_path);
    for (const std::string& w : log.warnings)
    {
      std::cerr << "warning: " << w << "\n";
    }
    std::cerr << "localizer_bench: " << carmen_path << ": " << alandr::io::carmenReadSummary(log) << "\n";
    const Pose2D laser_in_base(log.frontlaser_offset_m, 0.0, 0.0);

    alandr::localization::ReferenceMapParams map_params;
    map_params.max_range = alandr::io::CARMEN_NO_RETURN_RANGE;
    std::vector<alandr::localization::PosedScan> posed;
    for (const auto& s : log.scans)
    {
      posed.push_back({compose(s.reference_pose, laser_in_base), &s.ranges, &s.angles});
    }
    const alandr::maps::OccupancyMap map = padded(alandr::localization::buildReferenceMap(posed, map_params), pad_m);
    if (!out_dir.empty())
    {
      mkdir(out_dir.c_str(), 0755);
    }

    std::vector<RunResult> runs;
    for (unsigned seed : seeds)
    {
      RunResult r = runSeed(log, map, params, laser_in_base, seed);
      if (!out_dir.empty())
      {
        alandr::tools::writeTrajectoryCsv(seeds_given ? out_dir + "/seed_" + std::to_string(seed) : out_dir, r.stamps,
                                          r.estimate);
      }
      std::cout << runJson(carmen_path, log, map, params, r) << std::endl;
      r.estimate.clear();
      r.stamps.clear();
      runs.push_back(std::move(r));
    }
    if (!out_dir.empty())
    {
      alandr::maps::saveMap(map, out_dir + "/reference_map");
    }
    if (seeds_given)
    {
      std::cout << seedsJson(carmen_path, runs) << std::endl;
    }
  }
  catch (const std::exception& e)
  {
    std::cerr << "localizer_bench: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
