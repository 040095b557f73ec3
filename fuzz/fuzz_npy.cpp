// .npy arrays (datasets, voxel grids, training pairs): the header parser and the conversions.
#include "fuzz_common.hpp"
#include "mpcmpnet/core/npy.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return mpcmpnet::fuzz::run([&] {
    using namespace mpcmpnet;
    const NpyArray a = parse_npy(fuzz::text(data, size), "fuzz.npy");
    a.as_float();
    a.as_double();
    a.as_int64();
  });
}
