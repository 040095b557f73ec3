// Problem files (.jsonl) for every system.
#include "fuzz_common.hpp"
#include "mpcmpnet/problems/problems.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return mpcmpnet::fuzz::run([&] {
    using namespace mpcmpnet;
    const std::string t = fuzz::text(data, size);
    for (const char* system : {"acrobot", "cartpole", "car", "quadrotor"}) try {
        problems_from_jsonl(t, "fuzz.jsonl", system);
      } catch (const Error&) {
      }
  });
}
