// SPDX-License-Identifier: BSD-3-Clause
// Recovery from localisation failure by random particles, Prob. Robotics Table 8.3 (Augmented_MCL), as amcl does it.
//
// A slow and a fast exponential average follow the mean measurement likelihood w_avg of each update:
// w_slow += alpha_slow (w_avg - w_slow), w_fast += alpha_fast (w_avg - w_fast) (the first update sets both). While the
// short-term likelihood falls below the long-term one, each resampled particle is replaced by a random pose with
// probability max(0, 1 - w_fast / w_slow). Alphas of 0 (amcl's default) disable recovery; amcl suggests 0.001 / 0.1.
// After a resampling that injected random particles both averages restart, as in amcl, so that one bad phase does
// not spiral into complete randomness.
#ifndef ALANDR_LOCALIZATION_RECOVERY_H
#define ALANDR_LOCALIZATION_RECOVERY_H

namespace alandr
{
namespace localization
{
struct RecoveryParams
{
  double alpha_slow = 0.0;  ///< amcl recovery_alpha_slow
  double alpha_fast = 0.0;  ///< amcl recovery_alpha_fast
};

class RecoveryMonitor
{
public:
  explicit RecoveryMonitor(const RecoveryParams& params = RecoveryParams()) : params_(params) {}

  /// Feeds the mean likelihood of one measurement update (any positive scale, the same at every update).
  void update(double w_avg);

  /// Probability that a resampled particle is replaced by a random one: max(0, 1 - w_fast / w_slow), 0 if disabled.
  double randomFraction() const;

  /// Restarts both averages (after random particles were injected, or a new initial pose).
  void reset();

  double wSlow() const
  {
    return w_slow_;
  }
  double wFast() const
  {
    return w_fast_;
  }

private:
  RecoveryParams params_;
  double w_slow_ = 0.0;
  double w_fast_ = 0.0;
};
}  // namespace localization
}  // namespace alandr

#endif  // ALANDR_LOCALIZATION_RECOVERY_H
