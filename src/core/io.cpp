#include "mpcmpnet/core/io.hpp"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "mpcmpnet/core/error.hpp"

namespace mpcmpnet {

std::string read_text_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) fail(path, "is a directory, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_file_atomic(const std::string& path, const std::string& contents) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  if (target.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(target.parent_path(), ec);
  }
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) fail(path, std::string("cannot write: ") + std::strerror(errno));
    const bool ok = std::fwrite(contents.data(), 1, contents.size(), f) == contents.size() &&
                    std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
    std::fclose(f);
    if (!ok) {
      std::remove(tmp.c_str());
      fail(path, "write failed (disk full?)");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    fail(path, std::string("cannot rename temporary file: ") + std::strerror(errno));
  }
}

Json read_json_file(const std::string& path) {
  return parse_json(read_text_file(path), path);
}

Json parse_json(const std::string& text, const std::string& where) {
  try {
    return Json::parse(text);
  } catch (const Json::exception& e) {  // parse errors, and numbers too large (out_of_range)
    fail(where, std::string("malformed JSON: ") + e.what());
  }
}

std::vector<Json> read_jsonl_file(const std::string& path) {
  return parse_jsonl(read_text_file(path), path);
}

std::vector<Json> parse_jsonl(const std::string& text, const std::string& path) {
  std::istringstream in(text);
  std::vector<Json> out;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    try {
      out.push_back(Json::parse(line));
    } catch (const Json::exception& e) {
      fail(path + ":" + std::to_string(number), std::string("malformed JSON line: ") + e.what());
    }
  }
  return out;
}

std::string dump_jsonl(const std::vector<Json>& lines) {
  std::string s;
  for (const Json& j : lines) {
    s += j.dump();
    s += '\n';
  }
  return s;
}

const Json& require_key(const Json& j, const std::string& key, const std::string& where) {
  if (!j.is_object()) fail(where, "expected a JSON object");
  auto it = j.find(key);
  if (it == j.end()) fail(where, "missing key \"" + key + "\"");
  return *it;
}

double require_finite_number(const Json& j, const std::string& what, const std::string& where) {
  if (!j.is_number()) fail(where, what + " must be a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(where, what + " must be finite");
  return v;
}

std::vector<double> require_number_array(const Json& j, const std::string& what,
                                         const std::string& where, std::size_t expected_size) {
  if (!j.is_array()) fail(where, what + " must be an array of numbers");
  if (expected_size != 0 && j.size() != expected_size)
    fail(where, what + " has " + std::to_string(j.size()) + " entries, expected " +
                    std::to_string(expected_size));
  std::vector<double> v;
  v.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) {
    // nlohmann parses NaN/Infinity literals as errors; null appears when NaN was dumped.
    if (!j[i].is_number()) fail(where, what + "[" + std::to_string(i) + "] is not a finite number");
    const double x = j[i].get<double>();
    if (!std::isfinite(x)) fail(where, what + "[" + std::to_string(i) + "] is not finite");
    v.push_back(x);
  }
  return v;
}

}  // namespace mpcmpnet
