#pragma once
// What a steer returns (steer/cem.hpp): its status, segments and edge, the per-pair seed of a
// batch, and the edge as JSON (`mpcmpnet steer`).
#include <cmath>
#include <cstdint>
#include <vector>

#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/systems/system.hpp"

namespace mpcmpnet {

enum class SteerStatus {
  Ok,                 // at least one valid step: segments is a usable edge
  NoValidMotion,      // every sampled motion was invalid from its first step
  NoProgress,         // valid motions exist, but staying put (zero steps) had the lowest loss
  AtTarget,           // the start is already within converge_r of the target (no edge needed)
  StartInvalid,       // the start is out of bounds or in collision
  TargetOutOfBounds,  // the target is outside the state bounds
  NonFinite,          // start or target has a NaN/inf component
};
inline const char* steer_status_name(SteerStatus s) {
  switch (s) {
    case SteerStatus::Ok:
      return "ok";
    case SteerStatus::NoValidMotion:
      return "no valid motion found";
    case SteerStatus::NoProgress:
      return "no sampled motion ends closer to the target than the start";
    case SteerStatus::AtTarget:
      return "start already within converge_r of the target";
    case SteerStatus::StartInvalid:
      return "start state is out of bounds or in collision";
    case SteerStatus::TargetOutOfBounds:
      return "target state is out of bounds";
    case SteerStatus::NonFinite:
      return "start or target is not finite";
  }
  return "?";
}

template <System S>
struct SteerSegment {
  typename S::Control control{};  // within the control bounds
  int steps = 0;                  // ≥ 1
  double duration = 0;            // steps·S::kDt
  typename S::State state{};      // state after the segment (exactly what propagate<S> gives)
};

template <System S>
struct SteerEdge {
  typename S::State start{}, target{};
  std::vector<SteerSegment<S>> segments;
  typename S::State end_state{};  // == segments.back().state, or start when there are none
  double loss = std::numeric_limits<double>::infinity();      // CEM loss of end_state
  double distance = std::numeric_limits<double>::infinity();  // S::distance(end_state, target)
  bool valid = false;                                         // segments non-empty (status Ok)
  SteerStatus status = SteerStatus::NoValidMotion;
  // Work done: iterations, sequences rolled out, integration steps simulated.
  int iterations = 0;
  std::int64_t rollouts = 0;
  std::int64_t steps_simulated = 0;

  double duration() const {
    double t = 0;
    for (const auto& s : segments) t += s.duration;
    return t;
  }
};

// The random stream of pair i of a batch with seed `seed`.
inline std::uint64_t steer_pair_seed(std::uint64_t seed, std::uint64_t i) {
  return derive_seed(seed, {0x57EE'0000ull, i});
}

// ---- JSON -------------------------------------------------------------------------------------

template <System S>
nlohmann::ordered_json steer_edge_to_json(const SteerEdge<S>& e) {
  nlohmann::ordered_json j;
  j["system"] = S::kName;
  j["start"] = e.start;
  j["target"] = e.target;
  nlohmann::ordered_json segs = nlohmann::ordered_json::array();
  for (const auto& s : e.segments) {
    nlohmann::ordered_json js;
    js["control"] = s.control;
    js["duration"] = s.duration;
    js["steps"] = s.steps;
    js["state"] = s.state;
    segs.push_back(std::move(js));
  }
  j["segments"] = std::move(segs);
  j["end_state"] = e.end_state;
  j["duration"] = e.duration();
  j["distance"] = std::isfinite(e.distance) ? nlohmann::ordered_json(e.distance) : nullptr;
  j["loss"] = std::isfinite(e.loss) ? nlohmann::ordered_json(e.loss) : nullptr;
  j["valid"] = e.valid;
  j["status"] = steer_status_name(e.status);
  j["iterations"] = e.iterations;
  j["rollouts"] = e.rollouts;
  j["steps_simulated"] = e.steps_simulated;
  return j;
}

}  // namespace mpcmpnet
