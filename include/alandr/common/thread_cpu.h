// SPDX-License-Identifier: BSD-3-Clause
// CPU time of the calling thread: what one core spent on it, independent of other load on the machine (the figure
// the benches and the SLAM back end report, docs/benchmarks.md).
#ifndef ALANDR_COMMON_THREAD_CPU_H
#define ALANDR_COMMON_THREAD_CPU_H

#include <time.h>

namespace alandr
{
/// Seconds of CPU time the calling thread has used (CLOCK_THREAD_CPUTIME_ID).
inline double threadCpuSeconds()
{
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace alandr

#endif  // ALANDR_COMMON_THREAD_CPU_H
