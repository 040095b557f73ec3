// Network weights files (safetensors layout): the header parser, the byte ranges, the shapes.
#include "fuzz_common.hpp"
#include "mpcmpnet/core/weights.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return mpcmpnet::fuzz::run([&] {
    using namespace mpcmpnet;
    for (const auto& [name, t] : parse_weights(fuzz::text(data, size), "fuzz.safetensors")) {
      std::size_t count = 1;
      for (auto d : t.shape) count *= static_cast<std::size_t>(d);
      if (count != t.data.size()) std::abort();  // a tensor's values fill its shape
    }
  });
}
