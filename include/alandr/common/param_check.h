// SPDX-License-Identifier: BSD-3-Clause
// The message of a refused parameter, one wording for the cores that check theirs (SlamParams, the correlative
// matcher, the pose graph): "<what> <name> = <value>: <rule>", e.g. "slam parameter map_size = 8: must be in
// [16, 65536]".
#ifndef ALANDR_COMMON_PARAM_CHECK_H
#define ALANDR_COMMON_PARAM_CHECK_H

#include <sstream>
#include <stdexcept>
#include <string>

namespace alandr
{
/// Throws std::invalid_argument naming the parameter, its value and the rule it breaks.
template <typename T>
[[noreturn]] void throwBadParam(const char* what, const std::string& name, const T& value, const std::string& rule)
{
  std::ostringstream ss;
  ss << what << " " << name << " = " << value << ": " << rule;
  throw std::invalid_argument(ss.str());
}

/// throwBadParam unless 'ok'.
inline void requireParam(bool ok, const char* what, const std::string& name, double value, const std::string& rule)
{
  if (!ok)
  {
    throwBadParam(what, name, value, rule);
  }
}
}  // namespace alandr

#endif  // ALANDR_COMMON_PARAM_CHECK_H
