// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/slam/slam_params_io.h"

#include <algorithm>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>

namespace alandr
{
namespace slam
{
namespace
{
std::string trim(const std::string& s)
{
  const size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos)
  {
    return "";
  }
  const size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

std::invalid_argument bad(const std::string& name, const std::string& value, const std::string& what)
{
  return std::invalid_argument("slam parameter " + name + ": bad value '" + value + "' (" + what + ")");
}

double toDouble(const std::string& name, const std::string& v)
{
  try
  {
    size_t pos = 0;
    const double d = std::stod(v, &pos);
    if (trim(v.substr(pos)).empty())
    {
      return d;
    }
  }
  catch (const std::exception&)
  {
  }
  throw bad(name, v, "expected a number");
}

int toInt(const std::string& name, const std::string& v)
{
  const double d = toDouble(name, v);
  if (d != static_cast<double>(static_cast<long>(d)))
  {
    throw bad(name, v, "expected an integer");
  }
  return static_cast<int>(d);
}

bool toBool(const std::string& name, const std::string& v)
{
  std::string l = v;
  std::transform(l.begin(), l.end(), l.begin(), ::tolower);
  if (l == "true" || l == "1" || l == "yes")
  {
    return true;
  }
  if (l == "false" || l == "0" || l == "no")
  {
    return false;
  }
  throw bad(name, v, "expected true or false");
}

std::vector<std::string> toList(const std::string& v)
{
  std::string s = trim(v);
  if (!s.empty() && s.front() == '[')
  {
    s = s.substr(1);
  }
  if (!s.empty() && s.back() == ']')
  {
    s.pop_back();
  }
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
  {
    item = trim(item);
    if (!item.empty())
    {
      out.push_back(item);
    }
  }
  return out;
}

using Setter = std::function<void(SlamParams&, const std::string&, const std::string&)>;
using Getter = std::function<std::string(const SlamParams&)>;
template <typename T>
using Field = T SlamParams::*;

/// Shortest text that reads back to the same double (17 significant digits at most).
std::string numberText(double v)
{
  std::ostringstream ss;
  for (int digits = 6; digits <= 17; ++digits)
  {
    ss.str("");
    ss.precision(digits);
    ss << v;
    if (std::stod(ss.str()) == v)
    {
      break;
    }
  }
  return ss.str();
}

struct Accessor
{
  Setter set;
  Getter get;
};

const std::map<std::string, Accessor>& accessors()
{
  static const std::map<std::string, Accessor> table = []
  {
    std::map<std::string, Accessor> t;
    auto dbl = [&t](const std::string& n, Field<double> f)
    {
      t[n] = {[f](SlamParams& p, const std::string& k, const std::string& v) { p.*f = toDouble(k, v); },
              [f](const SlamParams& p) { return numberText(p.*f); }};
    };
    auto integer = [&t](const std::string& n, Field<int> f)
    {
      t[n] = {[f](SlamParams& p, const std::string& k, const std::string& v) { p.*f = toInt(k, v); },
              [f](const SlamParams& p) { return std::to_string(p.*f); }};
    };
    auto boolean = [&t](const std::string& n, Field<bool> f)
    {
      t[n] = {[f](SlamParams& p, const std::string& k, const std::string& v) { p.*f = toBool(k, v); },
              [f](const SlamParams& p) { return std::string(p.*f ? "true" : "false"); }};
    };
    dbl("map_resolution", &SlamParams::map_resolution);
    integer("map_size", &SlamParams::map_size);
    dbl("map_start_x", &SlamParams::map_start_x);
    dbl("map_start_y", &SlamParams::map_start_y);
    integer("map_multi_res_levels", &SlamParams::map_multi_res_levels);
    dbl("update_factor_free", &SlamParams::update_factor_free);
    dbl("update_factor_occupied", &SlamParams::update_factor_occupied);
    dbl("map_free_margin_m", &SlamParams::map_free_margin_m);
    dbl("map_update_distance_thresh", &SlamParams::map_update_distance_thresh);
    dbl("map_update_angle_thresh", &SlamParams::map_update_angle_thresh);
    dbl("laser_min_dist", &SlamParams::laser_min_dist);
    dbl("laser_max_dist", &SlamParams::laser_max_dist);
    dbl("logodds_clamp", &SlamParams::logodds_clamp);
    boolean("use_odometry_prior", &SlamParams::use_odometry_prior);
    integer("match_smoothed_from_level", &SlamParams::match_smoothed_from_level);
    dbl("huber_delta", &SlamParams::huber_delta);
    dbl("prior_weight_trans", &SlamParams::prior_weight_trans);
    dbl("prior_weight_rot", &SlamParams::prior_weight_rot);
    dbl("prior_weight_trans_still", &SlamParams::prior_weight_trans_still);
    dbl("prior_still_trans_m", &SlamParams::prior_still_trans_m);
    dbl("match_max_correction_m", &SlamParams::match_max_correction_m);
    dbl("match_max_correction_rad", &SlamParams::match_max_correction_rad);
    dbl("match_max_correction_rad_per_rad", &SlamParams::match_max_correction_rad_per_rad);
    dbl("match_min_score", &SlamParams::match_min_score);
    dbl("match_rotation_search", &SlamParams::match_rotation_search);
    dbl("match_rotation_search_step", &SlamParams::match_rotation_search_step);
    dbl("match_rotation_search_margin", &SlamParams::match_rotation_search_margin);
    dbl("match_seed_check_margin", &SlamParams::match_seed_check_margin);
    integer("match_min_points", &SlamParams::match_min_points);
    boolean("map_grow", &SlamParams::map_grow);
    dbl("map_edge_margin", &SlamParams::map_edge_margin);
    dbl("time_jump_reset_s", &SlamParams::time_jump_reset_s);
    integer("submap_scans", &SlamParams::submap_scans);
    integer("submap_size", &SlamParams::submap_size);
    boolean("map_update_thread", &SlamParams::map_update_thread);
    boolean("loop_closure", &SlamParams::loop_closure);
    integer("loop_search_every", &SlamParams::loop_search_every);
    dbl("loop_search_distance_m", &SlamParams::loop_search_distance_m);
    dbl("loop_linear_window_m", &SlamParams::loop_linear_window_m);
    dbl("loop_angular_window_rad", &SlamParams::loop_angular_window_rad);
    dbl("loop_window_growth_per_m", &SlamParams::loop_window_growth_per_m);
    dbl("loop_window_max_scale", &SlamParams::loop_window_max_scale);
    dbl("loop_min_score", &SlamParams::loop_min_score);
    dbl("loop_point_spacing_m", &SlamParams::loop_point_spacing_m);
    dbl("loop_retry_distance_m", &SlamParams::loop_retry_distance_m);
    dbl("loop_retry_angle_rad", &SlamParams::loop_retry_angle_rad);
    dbl("loop_min_eigen_ratio", &SlamParams::loop_min_eigen_ratio);
    dbl("loop_sigma_m", &SlamParams::loop_sigma_m);
    dbl("loop_sigma_rad", &SlamParams::loop_sigma_rad);
    dbl("loop_huber_scale", &SlamParams::loop_huber_scale);
    dbl("loop_max_chi2", &SlamParams::loop_max_chi2);
    dbl("local_sigma_m", &SlamParams::local_sigma_m);
    dbl("local_sigma_rad", &SlamParams::local_sigma_rad);
    integer("optimize_every", &SlamParams::optimize_every);
    dbl("map_compose_tolerance_cells", &SlamParams::map_compose_tolerance_cells);
    t["match_iterations"] = {[](SlamParams& p, const std::string& k, const std::string& v)
                             {
                               std::vector<int> its;
                               for (const auto& item : toList(v))
                               {
                                 its.push_back(toInt(k, item));
                               }
                               if (its.empty())
                               {
                                 throw bad(k, v, "expected a list of integers, finest level first");
                               }
                               p.match_iterations = its;
                             },
                             [](const SlamParams& p)
                             {
                               std::string text = "[";
                               for (size_t i = 0; i < p.match_iterations.size(); ++i)
                               {
                                 text += (i ? ", " : "") + std::to_string(p.match_iterations[i]);
                               }
                               return text + "]";
                             }};
    t["initial_pose"] = {[](SlamParams& p, const std::string& k, const std::string& v)
                         {
                           const auto items = toList(v);
                           if (items.size() != 3)
                           {
                             throw bad(k, v, "expected [x, y, yaw]");
                           }
                           p.initial_pose = Pose2D(toDouble(k, items[0]), toDouble(k, items[1]), toDouble(k, items[2]));
                         },
                         [](const SlamParams& p)
                         {
                           return "[" + numberText(p.initial_pose.x) + ", " + numberText(p.initial_pose.y) + ", " +
                                  numberText(p.initial_pose.theta) + "]";
                         }};
    return t;
  }();
  return table;
}
}  // namespace

const std::vector<std::string>& slamParamNames()
{
  static const std::vector<std::string> names = []
  {
    std::vector<std::string> n;
    for (const auto& kv : accessors())
    {
      n.push_back(kv.first);
    }
    return n;
  }();
  return names;
}

bool setSlamParam(SlamParams& params, const std::string& name, const std::string& value)
{
  const auto it = accessors().find(name);
  if (it == accessors().end())
  {
    return false;
  }
  it->second.set(params, name, trim(value));
  return true;
}

std::string slamParamText(const SlamParams& params, const std::string& name)
{
  const auto it = accessors().find(name);
  if (it == accessors().end())
  {
    throw std::invalid_argument("slam parameter " + name + ": unknown name");
  }
  return it->second.get(params);
}

std::map<std::string, std::string> readFlatYaml(const std::string& path)
{
  std::ifstream f(path);
  if (!f)
  {
    throw std::runtime_error("cannot open parameter file '" + path + "'");
  }
  std::map<std::string, std::string> out;
  std::string line;
  int line_no = 0;
  while (std::getline(f, line))
  {
    ++line_no;
    const size_t hash = line.find('#');
    if (hash != std::string::npos)
    {
      line = line.substr(0, hash);
    }
    if (trim(line).empty())
    {
      continue;
    }
    const size_t colon = line.find(':');
    if (colon == std::string::npos || line[0] == ' ' || line[0] == '\t')
    {
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": expected 'key: value' at top level, got '" +
                               trim(line) + "'");
    }
    std::string value = trim(line.substr(colon + 1));
    if (value.size() >= 2 && (value.front() == '"' || value.front() == '\'') && value.back() == value.front())
    {
      value = value.substr(1, value.size() - 2);
    }
    out[trim(line.substr(0, colon))] = value;
  }
  return out;
}

SlamParams loadSlamParams(const std::string& path, SlamParams base, std::vector<std::string>* ignored)
{
  for (const auto& kv : readFlatYaml(path))
  {
    try
    {
      if (!setSlamParam(base, kv.first, kv.second) && ignored)
      {
        ignored->push_back(kv.first);
      }
    }
    catch (const std::invalid_argument& e)
    {
      throw std::invalid_argument(path + ": " + e.what());
    }
  }
  return base;
}

ScanFilterParams scanFilterParams(const SlamParams& params)
{
  ScanFilterParams f;
  f.laser_min_dist = params.laser_min_dist;
  f.laser_max_dist = params.laser_max_dist;
  return f;
}
}  // namespace slam
}  // namespace alandr
