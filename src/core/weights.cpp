// The safetensors layout for network weights (weights.hpp).
#include "mpcmpnet/core/weights.hpp"

#include <bit>
#include <cstring>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/io.hpp"

namespace mpcmpnet {

static_assert(std::endian::native == std::endian::little, "weights files are little-endian");

void write_weights(const std::string& path, const Weights& weights,
                   const std::map<std::string, std::string>& metadata) {
  Json header = Json::object();
  if (!metadata.empty()) header["__metadata__"] = metadata;
  std::uint64_t offset = 0;
  for (const auto& [name, t] : weights) {
    std::uint64_t count = 1;
    for (auto d : t.shape) count *= static_cast<std::uint64_t>(d);
    if (count != t.data.size())
      fail(path,
           "tensor '" + name + "' has " + std::to_string(t.data.size()) + " values for its shape");
    header[name] = {
        {"dtype", "F32"}, {"shape", t.shape}, {"data_offsets", {offset, offset + 4 * count}}};
    offset += 4 * count;
  }
  std::string h = header.dump();
  h.append((8 - h.size() % 8) % 8, ' ');  // the data starts 8-byte aligned
  std::string out(8, '\0');
  const std::uint64_t n = h.size();
  std::memcpy(out.data(), &n, 8);
  out += h;
  out.reserve(out.size() + offset);
  for (const auto& [name, t] : weights)
    if (!t.data.empty())
      out.append(reinterpret_cast<const char*>(t.data.data()), 4 * t.data.size());
  write_file_atomic(path, out);
}

Weights read_weights(const std::string& path) {
  return parse_weights(read_text_file(path), path);
}

Weights parse_weights(const std::string& bytes, const std::string& path) {
  if (bytes.size() < 8) fail(path, "not a weights file (shorter than its 8-byte header length)");
  std::uint64_t n = 0;
  std::memcpy(&n, bytes.data(), 8);
  if (n > bytes.size() - 8) fail(path, "not a weights file (header length past the end)");
  Json header;
  try {
    header = Json::parse(bytes.substr(8, n));
  } catch (const Json::exception& e) {
    fail(path, std::string("not a weights file (header is not JSON: ") + e.what() + ")");
  }
  if (!header.is_object()) fail(path, "not a weights file (header is not a JSON object)");
  const std::uint64_t data_size = bytes.size() - 8 - n;
  const char* data = bytes.data() + 8 + n;
  Weights w;
  for (auto it = header.begin(); it != header.end(); ++it) {
    if (it.key() == "__metadata__") continue;
    const Json& e = it.value();
    const std::string where = "tensor '" + it.key() + "'";
    try {
      if (e.at("dtype").get<std::string>() != "F32")
        fail(path, where + " is " + e.at("dtype").get<std::string>() + "; only F32 is read");
      WeightTensor t;
      t.shape = e.at("shape").get<std::vector<std::int64_t>>();
      const auto range = e.at("data_offsets").get<std::vector<std::uint64_t>>();
      std::uint64_t count = 1;
      for (auto d : t.shape) {
        if (d < 0) fail(path, where + " has a negative dimension");
        // No product past what the file holds (and so no overflow).
        if (d > 0 && count > data_size / 4 / static_cast<std::uint64_t>(d))
          fail(path, where + ": its shape holds more values than the file");
        count *= static_cast<std::uint64_t>(d);
      }
      if (range.size() != 2 || range[0] > range[1] || range[1] > data_size ||
          range[1] - range[0] != 4 * count)
        fail(path, where + ": its byte range does not match its shape or the file");
      t.data.resize(count);
      if (count > 0) std::memcpy(t.data.data(), data + range[0], 4 * count);
      w.emplace(it.key(), std::move(t));
    } catch (const Json::exception& ex) {
      fail(path, where + ": malformed entry (" + ex.what() + ")");
    }
  }
  return w;
}

}  // namespace mpcmpnet
