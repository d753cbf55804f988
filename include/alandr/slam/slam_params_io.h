// SPDX-License-Identifier: BSD-3-Clause
// The one table of SLAM parameter names: setting SlamParams / ScanFilterParams fields from strings (for the node's
// parameter server values and for slam_bench --param-file), and a reader for flat YAML files such as config/slam.yaml
// ("key: value" lines, "# comments", lists as [a, b, c]; nested maps are not supported).
#ifndef ALANDR_SLAM_SLAM_PARAMS_IO_H
#define ALANDR_SLAM_SLAM_PARAMS_IO_H

#include <map>
#include <string>
#include <vector>

#include "alandr/slam/hector_slam.h"

namespace alandr
{
namespace slam
{
/// Names accepted by setSlamParam (SlamParams fields; laser_min/max_dist also set the filter).
const std::vector<std::string>& slamParamNames();

/// Sets one parameter from its text ("0.05", "true", "[5, 3, 3]", initial_pose as "[x, y, yaw]").
/// Returns false for an unknown name; throws std::invalid_argument naming key and value for a bad value.
bool setSlamParam(SlamParams& params, const std::string& name, const std::string& value);

/// The value of one parameter as setSlamParam reads it back exactly ("0.05", "true", "[6, 4, 4]"). Throws
/// std::invalid_argument for an unknown name.
std::string slamParamText(const SlamParams& params, const std::string& name);

/// Reads a flat YAML file into key -> raw value text. Throws std::runtime_error naming the file and line.
std::map<std::string, std::string> readFlatYaml(const std::string& path);

/// Applies every known key of a flat YAML file; unknown keys (e.g. frame names) are returned in 'ignored'.
SlamParams loadSlamParams(const std::string& path, SlamParams base, std::vector<std::string>* ignored = nullptr);

/// Filter parameters taken from the SLAM parameters (laser_min_dist, laser_max_dist).
ScanFilterParams scanFilterParams(const SlamParams& params);
}  // namespace slam
}  // namespace alandr

#endif  // ALANDR_SLAM_SLAM_PARAMS_IO_H
