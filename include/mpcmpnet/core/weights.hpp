#pragma once
// Network weights as named float32 tensors in the safetensors layout (docs/FORMATS.md,
// "Weights"): an 8-byte little-endian header length, a JSON header naming each tensor's dtype,
// shape and byte range, then the raw little-endian data. Read and written without libtorch, so
// a program that only plans needs no libtorch; numpy or the `safetensors` package read the file
// too.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace mpcmpnet {

struct WeightTensor {
  std::vector<std::int64_t> shape;
  std::vector<float> data;  // row-major, product(shape) values
};
using Weights = std::map<std::string, WeightTensor>;

// Writes atomically (temp + rename). `metadata`: string pairs stored in the header's
// "__metadata__".
void write_weights(const std::string& path, const Weights& weights,
                   const std::map<std::string, std::string>& metadata = {});
// Throws Error naming the file for a missing or malformed file, a dtype other than F32, or
// a byte range that does not match its shape.
Weights read_weights(const std::string& path);
// The same from the file's bytes; `path` names it in errors.
Weights parse_weights(const std::string& bytes, const std::string& path);

}  // namespace mpcmpnet
