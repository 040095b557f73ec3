// World files: world_from_json, then voxelisation of whatever it accepted.
#include "fuzz_common.hpp"
#include "mpcmpnet/world/voxel.hpp"
#include "mpcmpnet/world/world.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return mpcmpnet::fuzz::run([&] {
    using namespace mpcmpnet;
    const World w = world_from_json(fuzz::parse_json(fuzz::text(data, size)), "fuzz.json");
    if (w.centers.size() <= 64) voxelize(w, voxel_spec_for(w.system));
  });
}
