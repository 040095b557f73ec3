#include "mpcmpnet/core/npy.hpp"

#include <cmath>
#include <cstring>
#include <type_traits>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/io.hpp"

namespace mpcmpnet {

namespace {

std::size_t item_size(const std::string& dtype) {
  if (dtype == "<f4") return 4;
  if (dtype == "<f8" || dtype == "<i8") return 8;
  return 0;
}

std::size_t product(const std::vector<std::size_t>& shape) {
  std::size_t n = 1;
  for (std::size_t s : shape) n *= s;
  return n;
}

template <class Out, class In>
std::vector<Out> convert(const NpyArray& a) {
  std::vector<Out> out(a.bytes.size() / sizeof(In));
  for (std::size_t i = 0; i < out.size(); ++i) {
    In v;
    std::memcpy(&v, a.bytes.data() + i * sizeof(In), sizeof(In));
    if constexpr (std::is_integral_v<Out> && std::is_floating_point_v<In>) {
      // Read as integers (ids, offsets): only whole values that fit, never a cast of NaN.
      if (!(v == std::floor(v) && std::fabs(v) < 9.2e18))
        fail(a.source, "element " + std::to_string(i) + " is not a whole number");
    }
    out[i] = static_cast<Out>(v);
  }
  return out;
}

template <class Out>
std::vector<Out> convert_any(const NpyArray& a) {
  if (a.dtype == "<f4") return convert<Out, float>(a);
  if (a.dtype == "<f8") return convert<Out, double>(a);
  return convert<Out, std::int64_t>(a);
}

}  // namespace

std::size_t NpyArray::size() const {
  return product(shape);
}
std::vector<float> NpyArray::as_float() const {
  return convert_any<float>(*this);
}
std::vector<double> NpyArray::as_double() const {
  return convert_any<double>(*this);
}
std::vector<std::int64_t> NpyArray::as_int64() const {
  return convert_any<std::int64_t>(*this);
}

std::string npy_encode(const std::string& dtype, const std::vector<std::size_t>& shape,
                       const void* data, std::size_t nbytes) {
  std::string shape_text = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    shape_text += std::to_string(shape[i]);
    if (shape.size() == 1 || i + 1 < shape.size()) shape_text += ",";
    if (i + 1 < shape.size()) shape_text += " ";
  }
  shape_text += ")";
  std::string header =
      "{'descr': '" + dtype + "', 'fortran_order': False, 'shape': " + shape_text + ", }";
  // Pad so that magic (6) + version (2) + length (2) + header is a multiple of 64, ending in \n.
  const std::size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::string out = "\x93NUMPY";
  out += static_cast<char>(1);
  out += static_cast<char>(0);
  out += static_cast<char>(header.size() & 0xff);
  out += static_cast<char>((header.size() >> 8) & 0xff);
  out += header;
  out.append(static_cast<const char*>(data), nbytes);
  return out;
}

void write_npy(const std::string& path, const std::vector<std::size_t>& shape,
               const std::vector<float>& data) {
  if (product(shape) != data.size()) fail(path, "npy shape does not match data size");
  write_file_atomic(path, npy_encode("<f4", shape, data.data(), data.size() * sizeof(float)));
}
void write_npy(const std::string& path, const std::vector<std::size_t>& shape,
               const std::vector<double>& data) {
  if (product(shape) != data.size()) fail(path, "npy shape does not match data size");
  write_file_atomic(path, npy_encode("<f8", shape, data.data(), data.size() * sizeof(double)));
}
void write_npy(const std::string& path, const std::vector<std::size_t>& shape,
               const std::vector<std::int64_t>& data) {
  if (product(shape) != data.size()) fail(path, "npy shape does not match data size");
  write_file_atomic(path,
                    npy_encode("<i8", shape, data.data(), data.size() * sizeof(std::int64_t)));
}

NpyArray read_npy(const std::string& path) {
  return parse_npy(read_text_file(path), path);
}

NpyArray parse_npy(const std::string& raw, const std::string& path) {
  if (raw.size() < 10 || raw.compare(0, 6, "\x93NUMPY") != 0) fail(path, "not a .npy file");
  const int major = static_cast<unsigned char>(raw[6]);
  std::size_t header_len, offset;
  if (major == 1) {
    header_len = static_cast<unsigned char>(raw[8]) | (static_cast<unsigned char>(raw[9]) << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (raw.size() < 12) fail(path, "truncated .npy header");
    header_len = 0;
    for (int i = 0; i < 4; ++i)
      header_len |= static_cast<std::size_t>(static_cast<unsigned char>(raw[8 + i])) << (8 * i);
    offset = 12;
  } else {
    fail(path, "unsupported .npy version " + std::to_string(major));
  }
  if (raw.size() < offset + header_len) fail(path, "truncated .npy header");
  const std::string header = raw.substr(offset, header_len);
  NpyArray a;
  const auto d = header.find("'descr':");
  const auto q1 = header.find('\'', d + 8);
  const auto q2 = header.find('\'', q1 + 1);
  if (d == std::string::npos || q1 == std::string::npos || q2 == std::string::npos)
    fail(path, "malformed .npy header (descr)");
  a.dtype = header.substr(q1 + 1, q2 - q1 - 1);
  if (item_size(a.dtype) == 0) fail(path, "unsupported dtype " + a.dtype);
  if (header.find("'fortran_order': True") != std::string::npos)
    fail(path, "fortran-order arrays are not supported");
  const auto s = header.find("'shape':");
  const auto p1 = header.find('(', s);
  const auto p2 = header.find(')', p1);
  if (s == std::string::npos || p1 == std::string::npos || p2 == std::string::npos)
    fail(path, "malformed .npy header (shape)");
  std::string dims = header.substr(p1 + 1, p2 - p1 - 1);
  std::size_t pos = 0;
  while (pos < dims.size()) {
    while (pos < dims.size() && (dims[pos] == ' ' || dims[pos] == ',')) ++pos;
    if (pos >= dims.size()) break;
    std::size_t end = pos;
    while (end < dims.size() && dims[end] >= '0' && dims[end] <= '9') ++end;
    if (end == pos || end - pos > 15) fail(path, "malformed .npy shape");
    a.shape.push_back(std::stoull(dims.substr(pos, end - pos)));
    pos = end;
  }
  // The element count must fit in memory before it is multiplied out (no wrap-around).
  std::size_t count = 1;
  for (std::size_t d : a.shape) {
    if (d != 0 && count > (std::size_t{1} << 40) / d) fail(path, ".npy shape is too large");
    count *= d;
  }
  const std::size_t nbytes = count * item_size(a.dtype);
  if (raw.size() - offset - header_len != nbytes)
    fail(path, "truncated or oversized .npy data: expected " + std::to_string(nbytes) +
                   " bytes, found " + std::to_string(raw.size() - offset - header_len));
  a.bytes.assign(raw.begin() + static_cast<std::ptrdiff_t>(offset + header_len), raw.end());
  a.source = path;
  return a;
}

}  // namespace mpcmpnet
