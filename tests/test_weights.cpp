// Weights files (core/weights.hpp): the safetensors layout without libtorch.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/core/weights.hpp"
#include "planning_fixture.hpp"

namespace {

using namespace mpcmpnet;

// The weights file: every tensor back bit for bit, the header a reader of the safetensors layout
// expects, and malformed files refused with the file's name.
TEST(Weights, RoundTripAndBadFilesRefused) {
  const std::filesystem::path dir = std::filesystem::path(test_temp_path("weights"));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string f = (dir / "w.safetensors").string();
  Weights w;
  w["a.weight"] = {{2, 3}, {1, -2, 3.5f, 1e-30f, -0.0f, 7}};
  w["b"] = {{1}, {0.25f}};
  write_weights(f, w, {{"what", "test"}});
  const Weights r = read_weights(f);
  ASSERT_EQ(r.size(), 2u);
  for (const auto& [name, t] : w) {
    EXPECT_EQ(r.at(name).shape, t.shape);
    EXPECT_EQ(std::memcmp(r.at(name).data.data(), t.data.data(), 4 * t.data.size()), 0) << name;
  }
  const std::string bytes = read_text_file(f);
  std::uint64_t n = 0;
  std::memcpy(&n, bytes.data(), 8);
  EXPECT_EQ((8 + n) % 8, 0u);  // the data starts aligned
  const Json h = Json::parse(bytes.substr(8, n));
  EXPECT_EQ(h["a.weight"]["dtype"], "F32");
  EXPECT_EQ(h["__metadata__"]["what"], "test");
  EXPECT_EQ(bytes.size(), 8 + n + 4 * 7);

  auto bad = [&](const std::string& contents, const std::string& expected) {
    write_file_atomic(f, contents);
    std::string e;
    try {
      read_weights(f);
    } catch (const Error& err) {
      e = err.what();
    }
    EXPECT_NE(e.find(f), std::string::npos) << e;
    EXPECT_NE(e.find(expected), std::string::npos) << e;
  };
  bad("abc", "shorter than");
  bad(std::string("\xff\xff\xff\xff\x00\x00\x00\x00", 8) + "{}", "past the end");
  auto with_header = [](const std::string& header, std::size_t data_bytes) {
    std::string s(8, '\0');
    const std::uint64_t len = header.size();
    std::memcpy(s.data(), &len, 8);
    return s + header + std::string(data_bytes, '\0');
  };
  bad(with_header("[1]", 0), "not a JSON object");
  bad(with_header(R"({"x":{"dtype":"F16","shape":[1],"data_offsets":[0,2]}})", 2), "F16");
  bad(with_header(R"({"x":{"dtype":"F32","shape":[1],"data_offsets":[0,8]}})", 8), "byte range");
  bad(with_header(R"({"x":{"dtype":"F32","shape":[2],"data_offsets":[8,16]}})", 12), "byte range");
  bad(with_header(R"({"x":{"dtype":"F32","shape":[3],"data_offsets":[0,12]}})", 8),
      "more values than the file");
  bad(with_header(R"({"x":{"dtype":"F32"}})", 0), "malformed entry");
  bad(with_header(R"({"x":{"dtype":"F32","shape":[4294967296,4294967296],"data_offsets":[0,0]}})",
                  0),
      "more values than the file");
}

}  // namespace
