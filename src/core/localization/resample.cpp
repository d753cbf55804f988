// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/localization/resample.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace alandr
{
namespace localization
{
std::vector<int> lowVarianceResample(const std::vector<double>& weights, int m, std::mt19937& rng)
{
  if (m < 0)
  {
    throw std::invalid_argument("lowVarianceResample: sample count must be >= 0, got " + std::to_string(m));
  }
  if (weights.empty())
  {
    throw std::invalid_argument("lowVarianceResample: no weights");
  }
  double total = 0.0;
  for (size_t i = 0; i < weights.size(); ++i)
  {
    if (!(weights[i] >= 0.0) || !std::isfinite(weights[i]))
    {
      throw std::invalid_argument("lowVarianceResample: weight " + std::to_string(i) + " is negative or not finite");
    }
    total += weights[i];
  }
  if (!(total > 0.0))
  {
    throw std::invalid_argument("lowVarianceResample: all weights are zero");
  }
  std::vector<int> out;
  out.reserve(static_cast<size_t>(m));
  if (m == 0)
  {
    return out;
  }
  // Table 4.4 with the weights scaled to sum to M: the comb's teeth sit at r + m, r ~ U[0, 1).
  const double scale = m / total;
  const double r = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
  double cumulative = weights[0] * scale;
  size_t i = 0;
  for (int k = 0; k < m; ++k)
  {
    const double u = r + k;
    while (u >= cumulative && i + 1 < weights.size())
    {
      ++i;
      cumulative += weights[i] * scale;
    }
    out.push_back(static_cast<int>(i));
  }
  return out;
}
}  // namespace localization
}  // namespace alandr
