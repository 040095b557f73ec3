#pragma once
// Minimal NumPy .npy (format 1.0) reader/writer for little-endian float32/float64/int64 arrays,
// C order, so that datasets and voxel grids load with numpy.load alone.
#include <cstdint>
#include <string>
#include <vector>

namespace mpcmpnet {

struct NpyArray {
  std::string dtype;  // "<f4", "<f8", "<i8"
  std::vector<std::size_t> shape;
  std::vector<char> bytes;  // raw little-endian data, C order
  std::string source;       // the file it was read from (named in conversion errors)

  std::size_t size() const;
  std::vector<float> as_float() const;
  std::vector<double> as_double() const;
  std::vector<std::int64_t> as_int64() const;
};

std::string npy_encode(const std::string& dtype, const std::vector<std::size_t>& shape,
                       const void* data, std::size_t nbytes);
void write_npy(const std::string& path, const std::vector<std::size_t>& shape,
               const std::vector<float>& data);
void write_npy(const std::string& path, const std::vector<std::size_t>& shape,
               const std::vector<double>& data);
void write_npy(const std::string& path, const std::vector<std::size_t>& shape,
               const std::vector<std::int64_t>& data);
NpyArray read_npy(const std::string& path);
// The same from the file's bytes; `path` names it in errors.
NpyArray parse_npy(const std::string& raw, const std::string& path);

}  // namespace mpcmpnet
