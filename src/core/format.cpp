#include <cstdio>
#include <string>

#include "mpcmpnet/systems/system.hpp"

namespace mpcmpnet {

std::string format_vector(const double* v, int n) {
  std::string s = "[";
  char buf[32];
  for (int i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%.6g", v[i]);
    s += buf;
    if (i + 1 < n) s += ", ";
  }
  return s + "]";
}

}  // namespace mpcmpnet
