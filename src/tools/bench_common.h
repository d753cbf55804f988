// SPDX-License-Identifier: BSD-3-Clause
// What slam_bench and localizer_bench share: the thread CPU timer their per-scan figures use and the trajectory file
// they write (docs/benchmarks.md).
#ifndef ALANDR_TOOLS_BENCH_COMMON_H
#define ALANDR_TOOLS_BENCH_COMMON_H

#include <sys/stat.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "alandr/common/pose2d.h"
#include "alandr/common/thread_cpu.h"

namespace alandr
{
namespace tools
{
using alandr::threadCpuSeconds;  // the thread CPU timer of the per-scan figures

/// Makes `dir` (one level) and writes dir/name (trajectory.csv by default): scan,t,x,y,theta, one row per pose,
/// 6 decimals.
/// Throws std::runtime_error naming the file when it cannot be written.
inline void writeTrajectoryCsv(const std::string& dir, const std::vector<double>& stamps,
                               const std::vector<Pose2D>& poses, const std::string& name = "trajectory.csv")
{
  mkdir(dir.c_str(), 0755);
  const std::string path = dir + "/" + name;
  std::ofstream csv(path);
  if (!csv)
  {
    throw std::runtime_error("cannot write '" + path + "'");
  }
  csv << "scan,t,x,y,theta\n";
  char line[256];
  for (size_t i = 0; i < poses.size() && i < stamps.size(); ++i)
  {
    std::snprintf(line, sizeof(line), "%zu,%.6f,%.6f,%.6f,%.6f\n", i, stamps[i], poses[i].x, poses[i].y,
                  poses[i].theta);
    csv << line;
  }
}
}  // namespace tools
}  // namespace alandr

#endif  // ALANDR_TOOLS_BENCH_COMMON_H
