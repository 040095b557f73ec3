#pragma once
// A scratch directory for one test, unique to the process and the instance (ctest runs tests in
// parallel processes), removed with everything in it when the test ends.
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <string>
#include <system_error>

namespace mpcmpnet::test_support {

struct TempDir {
  std::filesystem::path path;
  // `create`: make the directory; otherwise only its name is reserved (for a command that
  // must create its own output folder).
  explicit TempDir(const std::string& prefix = "mpcmpnet_test", bool create = true) {
    static std::atomic<int> counter{0};
    path = std::filesystem::temp_directory_path() /
           (prefix + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(path);
    if (create) std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string str() const { return path.string(); }
};

}  // namespace mpcmpnet::test_support
