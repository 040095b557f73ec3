#include "mpcmpnet/core/checked.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "mpcmpnet/core/error.hpp"

namespace mpcmpnet {

std::string format_number(double v) {
  char buf[40];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

namespace {
std::string range_text(double lo, double hi) {
  if (lo <= -1e300) return "at most " + format_number(hi);
  if (hi >= 1e300) return "at least " + format_number(lo);
  return "in [" + format_number(lo) + ", " + format_number(hi) + "]";
}
std::string integer_range_text(std::int64_t lo, std::int64_t hi) {
  constexpr auto kMin = std::numeric_limits<std::int64_t>::min();
  constexpr auto kMax = std::numeric_limits<std::int64_t>::max();
  if (lo == kMin && hi == kMax) return "";
  if (lo == kMin) return " at most " + std::to_string(hi);
  if (hi == kMax) return " of at least " + std::to_string(lo);
  return " in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
}
}  // namespace

double check_real(double v, const std::string& what, double lo, double hi) {
  if (!std::isfinite(v)) fail(what, "must be a finite number (got " + format_number(v) + ")");
  if (!(v >= lo && v <= hi))
    fail(what, "must be " + range_text(lo, hi) + " (got " + format_number(v) + ")");
  return v;
}

std::int64_t check_integer(double v, const std::string& what, std::int64_t lo, std::int64_t hi) {
  const std::string want = "must be a whole number" + integer_range_text(lo, hi);
  if (!std::isfinite(v) || v != std::floor(v)) fail(what, want + " (got " + format_number(v) + ")");
  // 2^63 is exactly representable; anything at or past it does not fit an int64.
  if (v < static_cast<double>(lo) || v > static_cast<double>(hi) || v >= 9223372036854775808.0)
    fail(what, want + " (got " + format_number(v) + ")");
  const auto n = static_cast<std::int64_t>(v);
  if (n < lo || n > hi) fail(what, want + " (got " + format_number(v) + ")");
  return n;
}

double json_real(const Json& j, const std::string& what, double lo, double hi) {
  if (!j.is_number()) fail(what, "must be a number (got " + j.dump() + ")");
  return check_real(j.get<double>(), what, lo, hi);
}

std::int64_t json_integer(const Json& j, const std::string& what, std::int64_t lo,
                          std::int64_t hi) {
  if (j.is_number_unsigned()) {
    const auto u = j.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()) ||
        static_cast<std::int64_t>(u) > hi || static_cast<std::int64_t>(u) < lo)
      fail(what, "must be a whole number" + integer_range_text(lo, hi) + " (got " +
                     std::to_string(u) + ")");
    return static_cast<std::int64_t>(u);
  }
  if (j.is_number_integer()) {
    const auto n = j.get<std::int64_t>();
    if (n < lo || n > hi)
      fail(what, "must be a whole number" + integer_range_text(lo, hi) + " (got " +
                     std::to_string(n) + ")");
    return n;
  }
  if (!j.is_number()) fail(what, "must be a whole number (got " + j.dump() + ")");
  return check_integer(j.get<double>(), what, lo, hi);
}

namespace {
double parse_number_text(const std::string& text, const std::string& what) {
  const char* begin = text.c_str();
  char* end = nullptr;
  const double v = std::strtod(begin, &end);
  if (text.empty() || end == begin || *end != '\0' || text.find_first_of(" \t\n") == 0)
    fail(what, "'" + text + "' is not a number");
  return v;
}
}  // namespace

double parse_real(const std::string& text, const std::string& what, double lo, double hi) {
  return check_real(parse_number_text(text, what), what, lo, hi);
}

std::int64_t parse_integer(const std::string& text, const std::string& what, std::int64_t lo,
                           std::int64_t hi) {
  // Plain digits are read exactly (past 2^53 a double would round); anything else as a double.
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  const long long n = std::strtoll(begin, &end, 10);
  if (!text.empty() && end != begin && *end == '\0' && errno == 0) {
    if (n < lo || n > hi)
      fail(what, "must be a whole number" + integer_range_text(lo, hi) + " (got " + text + ")");
    return n;
  }
  return check_integer(parse_number_text(text, what), what, lo, hi);
}

}  // namespace mpcmpnet
