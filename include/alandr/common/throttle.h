// SPDX-License-Identifier: BSD-3-Clause
// Rate limiter for repeated warnings (a missing tf, bad scans): the node logs when ready() says so. Time is passed
// in (seconds, any clock), so it is testable without ROS; a clock that jumps back re-arms it.
#ifndef ALANDR_COMMON_THROTTLE_H
#define ALANDR_COMMON_THROTTLE_H

namespace alandr
{
class Throttle
{
public:
  explicit Throttle(double period_s) : period_s_(period_s) {}
  /// True at the first call, then at most once per period; counts the suppressed calls in between.
  bool ready(double now_s)
  {
    if (!armed_ || now_s - last_s_ >= period_s_ || now_s < last_s_)
    {
      armed_ = true;
      last_s_ = now_s;
      last_suppressed_ = suppressed_;
      suppressed_ = 0;
      return true;
    }
    ++suppressed_;
    return false;
  }
  /// Calls suppressed before the last one that returned true.
  int suppressedBefore() const
  {
    return last_suppressed_;
  }

private:
  double period_s_;
  double last_s_ = 0.0;
  bool armed_ = false;
  int suppressed_ = 0;
  int last_suppressed_ = 0;
};
}  // namespace alandr

#endif  // ALANDR_COMMON_THROTTLE_H
