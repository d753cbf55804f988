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
/// an update, the odometry noise is of the size of the odometry's own error between scans, 5 % of the particles cover
/// an odometry that is plain wrong (Freiburg 079 reports driving forward while the base backs up 0.7 m), and a scan
/// that fits nowhere near the estimate is ridden through (the largest drop of the best fit on Intel, ACES and Freiburg
/// 079 is 0.73 per beam; a scan from elsewhere drops by 3.4-3.9).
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
  // sigma_hit is the size of the map's and the poses' errors, not amcl's 0.2 m: blurred by 0.2 m, the few beams on
  // the door frames that tell the position along a corridor are outweighed by the rest along the walls (ACES scans
  // 50 and 298 fit best 0.48-0.54 m ahead of the reference at 0.2 m; at 0.1 m the fit at the reference is the best
  // within 0.08 m or 0.5 nats), while the odometry and the scans just before agree with the reference to 5 cm.
  p.laser_sigma_hit = 0.1;
  p.laser_likelihood_max_dist = 2.0;
  // 1 deg beams reaching several metres average the field's half-cell staircase out on these logs (same accuracy
  // with and without), so the cheaper nearest-cell lookup is used here.
  p.laser_likelihood_interpolate = false;
  // The odometry between scans is right to 6-7 % of the step along it and 0.04-0.09 rad of heading per metre (rms
  // against the corrected poses, Intel and ACES). The former 0.05 is 22 % and 0.22 rad per metre: a 1-2 m step spreads
  // the particles too thin for the few near the truth to carry the estimate (ACES with every 11th scan left out:
  // the best particle 0.6 m off where the scan fits at the reference). alpha2 = alpha3 = 0.01 (10 %, 0.1 rad per m)
  // still covers every log's rms error; the outlier particles cover the rest.
  p.odom_alpha1 = 0.1;
  p.odom_alpha2 = 0.01;
  p.odom_alpha3 = 0.01;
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
