#pragma once
// Numbers from users — command-line flags, --params and JSON fields — are checked here, in one
// place: type, whole-ness, range, finiteness and overflow. Every check fails with one line
// "<what>: <problem>" where `what` names the flag, key or file field at fault.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/io.hpp"

namespace mpcmpnet {

// Shortest text that reads back as the same double ("0.1", "1e+12", "3").
std::string format_number(double v);

// A real number: finite and in [lo, hi].
double check_real(double v, const std::string& what, double lo = -1e300, double hi = 1e300);
// A whole number in [lo, hi]; a double holding one ("1e6") is accepted.
std::int64_t check_integer(double v, const std::string& what,
                           std::int64_t lo = std::numeric_limits<std::int64_t>::min(),
                           std::int64_t hi = std::numeric_limits<std::int64_t>::max());

// The same checks on a JSON value (which must be a number).
double json_real(const Json& j, const std::string& what, double lo = -1e300, double hi = 1e300);
std::int64_t json_integer(const Json& j, const std::string& what,
                          std::int64_t lo = std::numeric_limits<std::int64_t>::min(),
                          std::int64_t hi = std::numeric_limits<std::int64_t>::max());

// The same checks on text (a flag's value): the whole text must be the number.
double parse_real(const std::string& text, const std::string& what, double lo = -1e300,
                  double hi = 1e300);
std::int64_t parse_integer(const std::string& text, const std::string& what,
                           std::int64_t lo = std::numeric_limits<std::int64_t>::min(),
                           std::int64_t hi = std::numeric_limits<std::int64_t>::max());

// A typed field from JSON, checked against its range: integers (int, int64, uint64 limited to
// int64), reals and booleans. `T`'s own range also bounds the value (no silent narrowing).
template <class T>
T json_field(const Json& j, const std::string& what, double lo, double hi) {
  if constexpr (std::is_same_v<T, bool>) {
    (void)lo;
    (void)hi;
    if (!j.is_boolean()) fail(what, "must be true or false");
    return j.get<bool>();
  } else if constexpr (std::is_integral_v<T>) {
    // Bounds as int64, clamped to what T and int64 hold (a double bound may exceed both).
    constexpr double kEdge = 9.2e18;
    const auto bound = [](double b) {
      return b <= -kEdge  ? std::numeric_limits<std::int64_t>::min()
             : b >= kEdge ? std::numeric_limits<std::int64_t>::max()
                          : static_cast<std::int64_t>(b);
    };
    std::int64_t ilo = bound(lo), ihi = bound(hi);
    if constexpr (std::is_signed_v<T>) {
      ilo = std::max<std::int64_t>(ilo, std::numeric_limits<T>::min());
      if constexpr (sizeof(T) < sizeof(std::int64_t))
        ihi = std::min<std::int64_t>(ihi, std::numeric_limits<T>::max());
    } else {
      ilo = std::max<std::int64_t>(ilo, 0);
      if constexpr (sizeof(T) < sizeof(std::int64_t))
        ihi = std::min<std::int64_t>(ihi, static_cast<std::int64_t>(std::numeric_limits<T>::max()));
    }
    return static_cast<T>(json_integer(j, what, ilo, ihi));
  } else {
    return static_cast<T>(json_real(j, what, lo, hi));
  }
}

}  // namespace mpcmpnet
