#pragma once
// Private to src/bench: how the reports write numbers.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace mpcmpnet::bench {

inline constexpr const char* kDash = "–";

// Times and costs (seconds): 2 decimals from 1 up, 3 significant digits below.
inline std::string fmt_num(double x) {
  if (!std::isfinite(x)) return kDash;
  const double a = std::fabs(x);
  int decimals = 2;
  if (a > 0 && a < 1) {
    const int exponent = static_cast<int>(std::floor(std::log10(a)));
    decimals = std::clamp(2 - exponent, 3, 9);
    // 0.09996 rounds to 0.1000: one digit fewer keeps 3 significant digits.
    const double scale = std::pow(10.0, decimals);
    if (std::round(a * scale) / scale >= std::pow(10.0, exponent + 1)) --decimals;
    if (std::round(a * std::pow(10.0, decimals)) >= std::pow(10.0, decimals)) decimals = 2;
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, x);
  return buf;
}

}  // namespace mpcmpnet::bench
