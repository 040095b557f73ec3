// Plan files: plan_from_json (inline worlds only: a path would read the disk), then verify.
#include "fuzz_common.hpp"
#include "mpcmpnet/plan/plan.hpp"
#include "mpcmpnet/plan/verify.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return mpcmpnet::fuzz::run([&] {
    using namespace mpcmpnet;
    const Json j = fuzz::parse_json(fuzz::text(data, size));
    if (j.is_object() && j.contains("world") && j["world"].is_string()) return;
    const Plan p = plan_from_json(j, "fuzz.json");
    double steps = 0;  // keep each input fast: verify replays every step
    for (const PlanSegment& s : p.segments) steps += s.duration / p.dt;
    if (steps <= 1e5) verify_plan(p);
  });
}
