// SPDX-License-Identifier: BSD-3-Clause
// The localiser's settings for real CARMEN logs, as localizer_bench runs them (docs/localization.md).
#ifndef ALANDR_LOCALIZATION_REAL_LOG_PARAMS_H
#define ALANDR_LOCALIZATION_REAL_LOG_PARAMS_H

#include "alandr/localization/localizer.h"

namespace alandr
{
namespace localization
{
/// Tuned for real logs, sparse (scans 0.5-0.8 m / 15-20 deg apart) and dense (10 Hz), with 1 deg beams: every scan is
/// an update, the odometry noise covers the wheel slip between scans, 5 % of the particles cover an odometry that is
/// plain wrong (Freiburg 079 reports driving forward while the base backs up 0.7 m), and a scan that fits nowhere near
/// the estimate is ridden through (the largest drop of the best fit on Intel, ACES and Freiburg 079 is 0.73 per beam;
/// a scan from elsewhere drops by 3.4-3.9).
inline LocalizerParams realLogParams()
{
  LocalizerParams p;
  p.min_particles = 1000;
  p.max_particles = 5000;
  p.update_min_d = 0.0;
  p.update_min_a = 0.0;
  p.resample_interval = 1;
  // w_slow's time constant is 1 / alpha_slow updates. amcl's 0.001 is longer than these logs (400-4800 updates), so
  // the fit of the first scans stayed the reference all along and ordinary stretches of worse fit drew random
  // particles (ACES from scan 7: 73 of 433 resamplings, KLD then grows the set towards 5000: 1.8-5.7 ms per update).
  p.recovery_alpha_slow = 0.005;
  p.recovery_alpha_fast = 0.1;
  p.laser_model_type = "likelihood_field_prob";
  p.laser_max_beams = 60;
  p.laser_z_hit = 0.9;
  p.laser_z_rand = 0.1;
  p.laser_sigma_hit = 0.2;
  p.laser_likelihood_max_dist = 2.0;
  // 1 deg beams reaching several metres average the field's half-cell staircase out on these logs (same accuracy
  // with and without), so the cheaper nearest-cell lookup is used here.
  p.laser_likelihood_interpolate = false;
  p.odom_alpha1 = 0.1;
  p.odom_alpha2 = 0.05;
  p.odom_alpha3 = 0.05;
  p.odom_alpha4 = 0.05;
  p.odom_outlier_fraction = 0.05;
  p.odom_outlier_radius_gain = 2.0;
  p.laser_outlier_drop = 1.5;
  p.laser_outlier_max_scans = 10;
  return p;
}
}  // namespace localization
}  // namespace alandr

#endif  // ALANDR_LOCALIZATION_REAL_LOG_PARAMS_H
