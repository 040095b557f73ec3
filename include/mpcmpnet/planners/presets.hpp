#pragma once
// Per-system tuning as data. A system's preset (models/presets/<system>.json, compiled into the
// library) lists the planner and CEM settings its measurements changed from the mechanism
// defaults (mpnet_mechanism_defaults), each with the reason:
//   {"system": "<name>", "both": {KEY: {"value": V, "why": "…"}, …}, "tree": {…}, "path": {…}}
// KEY is a `--params` key, read by the same reader; "both" applies to MP-Tree and MP-Path, then
// the mode's own section. A system without a preset plans with the mechanism defaults.
#include <string>

#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/planners/params.hpp"

namespace mpcmpnet {

// A preset file's text parsed and checked: "system" must be `system`, the sections both / tree /
// path, every entry {"value": …, "why": "a reason"} ("about" is free text).
Json parse_preset(const std::string& system, const std::string& text);

// The system's preset as written (an empty object when it has none); parsed and checked once.
const Json& planner_preset(const std::string& system);

// The preset's values for `mode` as `--params` JSON ("both", then the mode's section).
Json preset_params(const std::string& system, SteerMode mode);

// The learned planners' defaults on S: the mechanism defaults with S's preset on top.
template <System S>
MpnetSettings mpnet_defaults(SteerMode mode) {
  MpnetSettings m = mpnet_mechanism_defaults<S>(mode);
  const Json params = preset_params(S::kName, mode);
  ParamReader r(params, false, std::string("models/presets/") + S::kName + ".json");
  read_mpnet_params<S>(r, m);
  r.require_all_read("the learned planners");
  return m;
}

// The CEM settings the mode's planner steers with on S.
template <System S>
CemSettings cem_defaults(SteerMode mode) {
  return mpnet_defaults<S>(mode).cem;
}

}  // namespace mpcmpnet
