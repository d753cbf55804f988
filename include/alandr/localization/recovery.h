// SPDX-License-Identifier: BSD-3-Clause
// Recovery from localisation failure by random particles, Prob. Robotics Table 8.3 (Augmented_MCL), as amcl does it.
//
// A slow and a fast exponential average follow the mean measurement likelihood w_avg of each update:
// w_slow += alpha_slow (w_avg - w_slow), w_fast += alpha_fast (w_avg - w_fast) (the first update sets both). While the
// short-term likelihood falls below the long-term one, each resampled particle is replaced by a random pose with
// probability max(0, 1 - w_fast / w_slow). Alphas of 0 (amcl's default) disable recovery; amcl suggests 0.001 / 0.1.
// Unlike amcl, the averages do not restart after an injection (as in the book): w_slow stays the reference of a
// localised filter, so a filter that has settled on a wrong mode keeps injecting until its fit is as good as before.
// The localiser feeds w_slow only while its set is compact and injects only then (localizer.h), and a dead band
// (min_fraction) ignores the ordinary ups and downs of the fit.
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
  /// Not in amcl: fractions 1 - w_fast / w_slow below this are treated as 0 (a dead band for the ordinary ups and
  /// downs of the fit; a lost filter's fit drops far more).
  double min_fraction = 0.0;
};

class RecoveryMonitor
{
public:
  explicit RecoveryMonitor(const RecoveryParams& params = RecoveryParams()) : params_(params) {}

  /// Feeds the mean likelihood of one measurement update (any positive scale, the same at every update). With
  /// learn_slow false only w_fast follows it: w_slow is the reference of a localised filter and is not learned from a
  /// set that is still spread over several hypotheses (see ParticleFilter::update).
  void update(double w_avg, bool learn_slow = true);

  /// Probability that a resampled particle is replaced by a random one: 1 - w_fast / w_slow when that is positive and
  /// at least min_fraction, else 0 (also 0 if disabled).
  double randomFraction() const;

  /// Restarts both averages (a new initial pose).
  void reset();

  /// Restarts w_fast only (global localisation: the reference w_slow of a localised filter is kept).
  void resetFast();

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
