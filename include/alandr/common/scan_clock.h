// SPDX-License-Identifier: BSD-3-Clause
// Which scans a node takes: one newer than the last it took, not a stale one (a late or misbehaving publisher on the
// scan topic: dropped), and after the clock itself went back (a looping bag, a restarted simulator: the node resets
// its tf buffer and state) whatever its stamp. A stamp older than the last one alone is never a time jump: only the
// clock (ros::Time::now()) going back is. After a restart (a new initial pose) the scans stamped at or before it are
// dropped too: they show the robot before it, and were still in flight or waiting for tf (a simulator reset moves the
// robot and zeroes odometry; such a scan would start the new map with the old view). Shared by slam_node and
// localizer_node; ROS-free: Time is any ordered type (ros::Time, seconds as double).
#ifndef ALANDR_COMMON_SCAN_CLOCK_H
#define ALANDR_COMMON_SCAN_CLOCK_H

namespace alandr
{
enum class ScanOrder
{
  NEWER,           ///< the first scan, or stamped after the last one taken: use it
  STALE,           ///< stamped at or before the last one taken, and the clock did not go back: drop it
  BEFORE_RESTART,  ///< stamped at or before the last restart, none taken since: a view from before it, drop it
  CLOCK_WENT_BACK  ///< the clock is earlier than when the last scan was taken: reset, then use it
};

template <class Time>
class ScanClock
{
public:
  /// stamp: the scan's header stamp; now: the clock when the scan is handled.
  ScanOrder classify(const Time& stamp, const Time& now) const
  {
    if (!have_last_ && !have_restart_)
    {
      return ScanOrder::NEWER;
    }
    if (now < last_now_)
    {
      return ScanOrder::CLOCK_WENT_BACK;
    }
    if (have_restart_ && !(restart_ < stamp))
    {
      return ScanOrder::BEFORE_RESTART;
    }
    return !have_last_ || last_stamp_ < stamp ? ScanOrder::NEWER : ScanOrder::STALE;
  }
  /// The node took this scan.
  void take(const Time& stamp, const Time& now)
  {
    have_last_ = true;
    last_stamp_ = stamp;
    last_now_ = now;
    have_restart_ = false;  // later scans must be newer than this one, so newer than the restart
  }
  /// The node restarted from a new pose with the clock at now: drop the scans stamped at or before it.
  void restart(const Time& now)
  {
    have_restart_ = true;
    restart_ = now;
    last_now_ = now;
  }
  /// The stamp of the last scan taken (Time() before the first).
  const Time& lastStamp() const
  {
    return last_stamp_;
  }
  /// The clock at the last restart (meaningful while classify() can return BEFORE_RESTART).
  const Time& restartStamp() const
  {
    return restart_;
  }

private:
  bool have_last_ = false;
  bool have_restart_ = false;
  Time last_stamp_{};
  Time last_now_{};
  Time restart_{};
};
}  // namespace alandr

#endif  // ALANDR_COMMON_SCAN_CLOCK_H
