#pragma once
// Shared by the libFuzzer targets: what counts as a finding. A reader may reject its input only
// with mpcmpnet::Error (the one-line message the CLI prints); any other exception, a crash, a
// sanitizer report or a hang is a finding.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/io.hpp"

namespace mpcmpnet::fuzz {

template <class Fn>
int run(Fn&& fn) {
  try {
    fn();
  } catch (const mpcmpnet::Error&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "finding: an exception other than mpcmpnet::Error: %s\n", e.what());
    std::abort();
  }
  return 0;
}

inline std::string text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// JSON as a file reader sees it (read_json_file's parse, its errors as mpcmpnet::Error).
inline Json parse_json(const std::string& s) {
  return mpcmpnet::parse_json(s, "fuzz input");
}

}  // namespace mpcmpnet::fuzz
