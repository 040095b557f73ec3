// Expert records (data/<system>/records/*.json) as the packer and statistics check them.
#include "fuzz_common.hpp"
#include "mpcmpnet/data/expert.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return mpcmpnet::fuzz::run([&] {
    using namespace mpcmpnet;
    check_record(fuzz::parse_json(fuzz::text(data, size)), 4, 1, "fuzz.json");
  });
}
