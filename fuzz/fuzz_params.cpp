// Planner parameters (--params JSON, bench's PLANNER=JSON) and training-pair options.
#include "fuzz_common.hpp"
#include "mpcmpnet/data/pairs.hpp"
#include "mpcmpnet/planning/planning.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return mpcmpnet::fuzz::run([&] {
    using namespace mpcmpnet;
    const std::string t = fuzz::text(data, size);
    for (const char* planner : {"sst", "mpnet-tree-nolearn", "mpnet-path-nolearn"}) try {
        check_planner_params(planner, parse_planner_params(t, planner));
      } catch (const Error&) {
      }
    PairOptions::from_json(fuzz::parse_json(t), "--pairs");
  });
}
