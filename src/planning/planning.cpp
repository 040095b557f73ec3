#include "mpcmpnet/planning/planning.hpp"

#include <algorithm>
#include <type_traits>
#include <vector>

#include "mpcmpnet/core/checked.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/planners/mpnet.hpp"
#include "mpcmpnet/planners/params.hpp"
#include "mpcmpnet/planners/presets.hpp"
#include "mpcmpnet/planners/sst.hpp"
#include "mpcmpnet/planners/uninformed_sampler.hpp"
#include "mpcmpnet/systems/registry.hpp"
#ifdef MPCMPNET_HAVE_OMPL
#include "mpcmpnet/ompl/ompl_planners.hpp"
#endif
#ifdef MPCMPNET_HAVE_NN
#include <unistd.h>

#include <filesystem>
#include <map>
#include <memory>

#include "mpcmpnet/nn/models.hpp"
#include "mpcmpnet/nn/sampler.hpp"
#endif

namespace mpcmpnet {

namespace {

constexpr const char* kModelDoc =
    "model folder or TorchScript file (empty: the shipped models/<system>)";

// The parameters our SST and OMPL's planners share (same names, same meaning).
template <class Settings>
Settings sst_like_settings_from(ParamReader& r) {
  Settings s;
  r.read("min_steps", s.min_steps, 1, 1e6,
         "shortest edge in integration steps (durations uniform in [min, max] steps)");
  r.read("max_steps", s.max_steps, 1, 1e6, "longest edge in integration steps");
  r.read("delta_near", s.delta_near, 0, 1e6, "BestNear radius δ_near (RRT: unused)");
  r.read("delta_drain", s.delta_drain, 0, 1e6, "witness radius δ_drain (RRT: unused)");
  r.read("goal_bias", s.goal_bias, 0, 1,
         "probability of sampling the goal instead of a uniform state");
  return s;
}

SstSettings sst_settings_from(ParamReader& r) {
  SstSettings s = sst_like_settings_from<SstSettings>(r);
  r.read("prune_displaced", s.prune_displaced,
         "a displaced representative becomes inactive and is pruned as a leaf (false: OMPL 1.5)");
  r.read("goal_check_steps", s.goal_check_steps,
         "test the goal after every step and end the edge there (false: end states only)");
  return s;
}

#ifdef MPCMPNET_HAVE_OMPL
OmplSettings ompl_settings_from(ParamReader& r) {
  return sst_like_settings_from<OmplSettings>(r);
}
#endif

template <System S>
typename S::State to_state(const std::vector<double>& v) {
  typename S::State x;
  for (int i = 0; i < S::kStateDim; ++i) x[i] = v[i];
  return x;
}

#ifdef MPCMPNET_HAVE_NN
// Loaded models stay cached for the process (bench runs many queries with the same model).
NeuralModels& cached_models(const std::string& path, const std::string& system) {
  // One copy per thread: a NeuralModels holds the world encoding and inference scratch, so
  // concurrent in-process bench runs (--in-process --jobs N) must not share one.
  static thread_local std::map<std::string, std::unique_ptr<NeuralModels>> cache;
  auto& slot = cache[path + "|" + system];
  if (!slot) slot = std::make_unique<NeuralModels>(NeuralModels::load(path, system));
  return *slot;
}
#endif

// The MPC-MPNet planners: the learned ones and their ablations (uninformed_sampler.hpp).
bool is_mpnet_planner(const std::string& name) {
  return name == "mpnet-path" || name == "mpnet-path-nod" || name == "mpnet-tree" ||
         name == "mpnet-path-nolearn" || name == "mpnet-tree-nolearn";
}

bool is_tree_planner(const std::string& name) {
  return name == "mpnet-tree" || name == "mpnet-tree-nolearn";
}

template <System S>
MpnetSettings mpnet_settings_from(const std::string& name, ParamReader& r) {
  MpnetSettings m = mpnet_defaults<S>(is_tree_planner(name) ? SteerMode::Tree : SteerMode::Path);
  if (name == "mpnet-path-nod") m.use_discriminator = false;
  read_mpnet_params<S>(r, m);
  return m;
}

// One MPC-MPNet query (Tree or Path by name) with `sampler` standing for the networks.
template <System S>
PlanResult solve_mpnet_with(const std::string& name, const PlanQuery& q, LearnedSampler<S>& sampler,
                            ParamReader& r) {
  MpnetSettings m = mpnet_settings_from<S>(name, r);
  if (!q.params.contains("threads") && q.threads > 0) m.threads = q.threads;
  if (is_tree_planner(name))
    return solve_mpnet_tree<S>(*q.world, to_state<S>(q.start), to_state<S>(q.goal), sampler,
                               q.termination, q.seed, m);
  return solve_mpnet_path<S>(*q.world, to_state<S>(q.start), to_state<S>(q.goal), sampler,
                             q.termination, q.seed, m);
}

}  // namespace

std::string resolve_model_path(const std::string& system, const std::string& requested) {
  namespace fs = std::filesystem;
  if (!requested.empty()) {
    if (!fs::exists(requested)) fail("--model", requested + " does not exist");
    return requested;
  }
  std::vector<fs::path> candidates = {fs::path("models") / system};
  char exe[4096];
  const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n > 0) {
    exe[n] = 0;
    // Next to a build's executable (build/../models) or an installed one (share/mpcmpnet).
    const fs::path prefix = fs::path(exe).parent_path().parent_path();
    candidates.push_back(prefix / "models" / system);
    candidates.push_back(prefix / "share" / "mpcmpnet" / "models" / system);
  }
  for (const auto& c : candidates)
    if (fs::exists(c / "model.json")) return c.string();
  fail("--model", "no shipped model for " + system + " (looked in " + candidates.front().string() +
                      (candidates.size() > 1 ? " and " + candidates.back().string() : "") +
                      "); train one with `mpcmpnet train` or pass --model");
}

bool shipped_model_exists(const std::string& system) {
#ifdef MPCMPNET_HAVE_NN
  try {
    resolve_model_path(system, "");
    return true;
  } catch (const Error&) {
    return false;
  }
#else
  return false;
#endif
}

std::vector<std::string> planner_names() {
  std::vector<std::string> names = {"sst"};
#ifdef MPCMPNET_HAVE_NN
  names.push_back("mpnet-path");
  names.push_back("mpnet-path-nod");
  names.push_back("mpnet-tree");
#endif
  names.push_back("mpnet-path-nolearn");
  names.push_back("mpnet-tree-nolearn");
#ifdef MPCMPNET_HAVE_OMPL
  names.push_back("ompl-sst");
  names.push_back("ompl-rrt");
#endif
  return names;
}

bool is_known_planner(const std::string& name) {
  for (const auto& n : planner_names())
    if (n == name) return true;
  return false;
}

void check_query_state(const World& w, const std::vector<double>& x, const std::string& what) {
  visit_system(w.system, [&](auto s) {
    using S = decltype(s);
    if (x.size() != static_cast<std::size_t>(S::kStateDim))
      fail(what, "has " + std::to_string(x.size()) + " entries, " + w.system + " states have " +
                     std::to_string(S::kStateDim));
    for (double v : x)
      if (!std::isfinite(v)) fail(what, "has a non-finite entry");
    const auto st = to_state<S>(x);
    if (!S::in_bounds(st))
      fail(what, format_vector(st.data(), S::kStateDim) + " is outside the " + w.system +
                     " state bounds");
    if (S::collides(st, w))
      fail(what, format_vector(st.data(), S::kStateDim) + " is in collision in " +
                     (w.source_path.empty() ? std::string("the world") : w.source_path));
  });
}

Json parse_planner_params(const std::string& text, const std::string& what) {
  if (text.empty()) return Json::object();
  const std::string prefix = what.empty() ? "" : what + ": ";
  Json j;
  try {
    j = Json::parse(text);
  } catch (const std::exception& e) {
    fail("--params", prefix + "malformed JSON: " + e.what());
  }
  if (!j.is_object()) fail("--params", prefix + "must be a JSON object");
  return j;
}

void check_planner_params(const std::string& planner, const Json& params) {
  if (params.is_null()) return;
  if (!params.is_object()) fail("--params", "must be a JSON object, e.g. '{\"goal_bias\":0.05}'");
  ParamReader r(params);
  if (planner == "sst") {
    sst_settings_from(r);
#ifdef MPCMPNET_HAVE_OMPL
  } else if (planner == "ompl-sst" || planner == "ompl-rrt") {
    ompl_settings_from(r);
#endif
  } else if (is_mpnet_planner(planner)) {
    std::string model;
    if (planner.ends_with("-nolearn")) {
      if (params.contains("model")) fail("--params", "\"model\": " + planner + " uses no network");
    } else {
      r.read("model", model, kModelDoc);
    }
    mpnet_settings_from<AnySystem>(planner, r);  // the keys are the same for every system
  } else {
    return;  // an unknown planner is reported by name where it is run
  }
  r.require_all_read(planner);
}

std::vector<ParamInfo> planner_parameters(const std::string& planner, const std::string& system) {
  if (!is_known_planner(planner)) fail("planner", "unknown planner '" + planner + "'");
  const Json none = Json::object();
  ParamReader r(none, true);
  visit_system(system, [&](auto sys) {
    using S = decltype(sys);
    if (planner == "sst") {
      sst_settings_from(r);
    } else if (is_mpnet_planner(planner)) {
      if (!planner.ends_with("-nolearn")) {
        std::string model;
        r.read("model", model, kModelDoc);
      }
      mpnet_settings_from<S>(planner, r);
#ifdef MPCMPNET_HAVE_OMPL
    } else {
      ompl_settings_from(r);
#endif
    }
    return 0;
  });
  std::vector<ParamInfo> out = r.declared();
  // −1 stands for "the system's SST value" in these settings; show the value itself.
  visit_system(system, [&](auto sys) {
    using S = decltype(sys);
    const std::pair<const char*, double> sst[] = {
        {"min_steps", S::kSstMinSteps},         {"max_steps", S::kSstMaxSteps},
        {"delta_near", S::kSstDeltaNear},       {"delta_drain", S::kSstDeltaDrain},
        {"explore_min_steps", S::kSstMinSteps}, {"explore_max_steps", S::kSstMaxSteps}};
    for (ParamInfo& p : out)
      for (const auto& [key, value] : sst)
        if (p.key == key && p.default_value.is_number() &&
            p.default_value.template get<double>() < 0)
          p.default_value =
              p.default_value.is_number_integer() ? Json(static_cast<int>(value)) : Json(value);
    return 0;
  });
  return out;
}

std::string param_range_text(const ParamInfo& p) {
  if (!p.ranged) return "-";
  return "[" + format_number(p.lo) + ", " + format_number(p.hi) + "]";
}

std::string parameter_reference_markdown(const std::string& planner) {
  std::vector<std::vector<ParamInfo>> per_system;
  for (const char* system : kSystemNames) per_system.push_back(planner_parameters(planner, system));
  std::string out = "| key | type | range |";
  for (const char* system : kSystemNames) out += std::string(" ") + system + " |";
  out += " meaning |\n|---|---|---|";
  for (std::size_t k = 0; k < std::size(kSystemNames); ++k) out += "---|";
  out += "---|\n";
  const auto cell = [](const Json& v) {
    std::string t =
        v.is_string() ? (v.get<std::string>().empty() ? "\"\"" : v.get<std::string>()) : v.dump();
    std::string escaped;
    for (char c : t) escaped += c == '|' ? std::string("\\|") : std::string(1, c);
    return "`" + escaped + "`";
  };
  for (std::size_t i = 0; i < per_system.front().size(); ++i) {
    const ParamInfo& p = per_system.front()[i];
    out += "| `" + p.key + "` | " + p.type + " | " + param_range_text(p) + " |";
    for (const auto& sys : per_system) out += " " + cell(sys.at(i).default_value) + " |";
    out += " " + p.doc + " |\n";
  }
  return out;
}

Json planner_parameter_defaults(const std::string& planner, const std::string& system) {
  Json out = Json::object();
  for (const ParamInfo& p : planner_parameters(planner, system)) out[p.key] = p.default_value;
  return out;
}

#ifdef MPCMPNET_HAVE_NN
MpnetSettings learned_planner_settings(const std::string& system, const std::string& planner,
                                       const Json& params) {
  if (!is_mpnet_planner(planner)) fail("planner", "'" + planner + "' is not a learned planner");
  check_planner_params(planner, params);
  ParamReader r(params);
  return visit_system(system,
                      [&](auto sys) { return mpnet_settings_from<decltype(sys)>(planner, r); });
}
#endif

PlanResult run_planner(const std::string& name, const PlanQuery& q) {
  if (!q.world) fail("planner", "no world");
  if (!is_known_planner(name)) {
    std::string known;
    for (const auto& n : planner_names()) known += (known.empty() ? "" : ", ") + n;
    fail("--planner", "unknown planner '" + name + "' (known: " + known + ")");
  }
  if (!(q.termination.time_limit_s > 0))
    fail("--time-limit",
         "must be positive (got " + std::to_string(q.termination.time_limit_s) + ")");
  check_planner_params(name, q.params);
  check_query_state(*q.world, q.start, "start");
  check_query_state(*q.world, q.goal, "goal");
  if (name == "sst") {
    ParamReader r(q.params);
    const SstSettings s = sst_settings_from(r);
    return visit_system(q.world->system, [&](auto sys) {
      using S = decltype(sys);
      return solve_sst<S>(*q.world, to_state<S>(q.start), to_state<S>(q.goal), q.termination,
                          q.seed, s);
    });
  }
  if (name.ends_with("-nolearn")) {
    if (!q.model.empty())
      fail("--model", name + " uses no network (it is the ablation without one)");
    ParamReader r(q.params);
    return visit_system(q.world->system, [&](auto sys) {
      using S = decltype(sys);
      UninformedSampler<S> sampler;
      return solve_mpnet_with<S>(name, q, sampler, r);
    });
  }
#ifdef MPCMPNET_HAVE_NN
  if (name == "mpnet-path" || name == "mpnet-path-nod" || name == "mpnet-tree") {
    // The model comes from --model, or from the planner parameters ({"model": PATH}, which the
    // bench records in its configuration), or is the shipped one.
    ParamReader r(q.params);
    std::string model;
    r.read("model", model, kModelDoc);
    if (!q.model.empty()) model = q.model;
    NeuralModels& models =
        cached_models(resolve_model_path(q.world->system, model), q.world->system);
    models.set_world(*q.world);
    return visit_system(q.world->system, [&](auto sys) {
      using S = decltype(sys);
      NeuralSampler<S> sampler(models);
      return solve_mpnet_with<S>(name, q, sampler, r);
    });
  }
#endif
#ifdef MPCMPNET_HAVE_OMPL
  if (name == "ompl-sst" || name == "ompl-rrt") {
    ParamReader r(q.params);
    const OmplSettings s = ompl_settings_from(r);
    return solve_ompl(name, *q.world, q.start, q.goal, q.termination, q.seed, s);
  }
#endif
  std::string known;
  for (const auto& n : planner_names()) known += (known.empty() ? "" : ", ") + n;
  fail("--planner", "unknown planner '" + name + "' (known: " + known + ")");
}

}  // namespace mpcmpnet
