#pragma once
// One exception type for bad input. The CLI prints what() as a single line and exits 2.
#include <stdexcept>
#include <string>

namespace mpcmpnet {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws Error with "<where>: <what>" so every message names the file or argument at fault.
[[noreturn]] inline void fail(const std::string& where, const std::string& what) {
  throw Error(where.empty() ? what : where + ": " + what);
}

}  // namespace mpcmpnet
