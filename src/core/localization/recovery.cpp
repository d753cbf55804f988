// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/localization/recovery.h"

#include <algorithm>
#include <cmath>

namespace alandr
{
namespace localization
{
void RecoveryMonitor::update(double w_avg, bool learn_slow)
{
  if (!std::isfinite(w_avg) || w_avg < 0.0)
  {
    return;
  }
  if (learn_slow)
  {
    w_slow_ = w_slow_ == 0.0 ? w_avg : w_slow_ + params_.alpha_slow * (w_avg - w_slow_);
  }
  w_fast_ = w_fast_ == 0.0 ? w_avg : w_fast_ + params_.alpha_fast * (w_avg - w_fast_);
}

double RecoveryMonitor::randomFraction() const
{
  if (params_.alpha_slow <= 0.0 || params_.alpha_fast <= 0.0 || !(w_slow_ > 0.0))
  {
    return 0.0;
  }
  const double fraction = 1.0 - w_fast_ / w_slow_;
  return fraction >= params_.min_fraction && fraction > 0.0 ? fraction : 0.0;
}

void RecoveryMonitor::reset()
{
  w_slow_ = 0.0;
  w_fast_ = 0.0;
}

void RecoveryMonitor::resetFast()
{
  w_fast_ = 0.0;
}
}  // namespace localization
}  // namespace alandr
