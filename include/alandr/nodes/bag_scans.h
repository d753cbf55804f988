// SPDX-License-Identifier: BSD-3-Clause
// Reads a bag (rosbag C++ API, no master) into per-scan records for slam_bench: the LaserScan, the laser pose on the
// base and the odometry pose from /tf and /tf_static at the scan stamp (tf2::BufferCore, interpolated exactly as
// slam_node's tf lookups are), and the /ground_truth pose (nav_msgs/Odometry, linearly interpolated) as reference.
#ifndef ALANDR_NODES_BAG_SCANS_H
#define ALANDR_NODES_BAG_SCANS_H

#include <string>
#include <vector>

#include "alandr/slam/logged_scan.h"

namespace alandr
{
namespace nodes
{
struct BagScanOptions
{
  std::string scan_topic = "scan";
  std::string ground_truth_topic = "ground_truth";
  std::string base_frame = "base_link";
  std::string odom_frame = "odom";
};

struct BagScans
{
  std::vector<slam::LoggedScan> scans;  ///< reference = /ground_truth
  std::vector<std::string> warnings;
};

/// Throws std::runtime_error naming the bag when it cannot be read or holds no scans on the topic.
BagScans readBagScans(const std::string& path, const BagScanOptions& options);
}  // namespace nodes
}  // namespace alandr

#endif  // ALANDR_NODES_BAG_SCANS_H
