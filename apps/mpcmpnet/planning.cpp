#include "planning.hpp"

#include <algorithm>
#include <vector>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/planners/sst.hpp"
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
#include "mpcmpnet/planners/mpnet.hpp"
#endif

namespace mpcmpnet::cli {

namespace {

template <class T>
T param_or(const Json& p, const char* key, T fallback) {
  auto it = p.find(key);
  if (it == p.end()) return fallback;
  try {
    return it->get<T>();
  } catch (const std::exception&) {
    fail("planner parameter", std::string("\"") + key + "\" has the wrong type");
  }
}

template <System S>
typename S::State to_state(const std::vector<double>& v) {
  typename S::State x;
  for (int i = 0; i < S::kStateDim; ++i) x[i] = v[i];
  return x;
}

#ifdef MPCMPNET_HAVE_NN
// Loaded models stay cached for the process (bench runs many queries with the same model).
NeuralModels& cached_models(const std::string& path, const std::string& system) {
  static std::map<std::string, std::unique_ptr<NeuralModels>> cache;
  auto& slot = cache[path + "|" + system];
  if (!slot) {
    set_torch_threads(1);
    slot = std::make_unique<NeuralModels>(NeuralModels::load(path, system));
  }
  return *slot;
}

template <class T>
void override_from(const Json& p, const char* key, T& field) {
  if (auto it = p.find(key); it != p.end()) {
    try {
      field = it->get<T>();
    } catch (const std::exception&) {
      fail("--params", std::string("\"") + key + "\" has the wrong type");
    }
  }
}

template <System S>
MpnetSettings mpnet_settings_from(const std::string& name, const Json& p) {
  MpnetSettings m = mpnet_defaults<S>(name == "mpnet-tree" ? SteerMode::Tree : SteerMode::Path);
  if (name == "mpnet-path-nod") m.use_discriminator = false;
  override_from(p, "delta_near", m.delta_near);
  override_from(p, "delta_drain", m.delta_drain);
  override_from(p, "goal_bias", m.goal_bias);
  override_from(p, "generator_samples", m.generator_samples);
  override_from(p, "use_discriminator", m.use_discriminator);
  override_from(p, "restart_after", m.restart_after);
  override_from(p, "batch", m.batch);
  override_from(p, "stage1_iterations", m.stage1_iterations);
  override_from(p, "stage2_iterations", m.stage2_iterations);
  override_from(p, "shooting_rollouts", m.shooting_rollouts);
  override_from(p, "threads", m.threads);
  override_from(p, "n_sample", m.cem.n_sample);
  override_from(p, "n_elite", m.cem.n_elite);
  override_from(p, "n_t", m.cem.n_t);
  override_from(p, "max_it", m.cem.max_it);
  override_from(p, "converge_r", m.cem.converge_r);
  override_from(p, "t_max", m.cem.t_max);
  override_from(p, "step_size", m.cem.step_size);
  override_from(p, "mu_t", m.cem.mu_t);
  override_from(p, "sigma_t", m.cem.sigma_t);
  return m;
}
#endif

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
    candidates.push_back(fs::path(exe).parent_path().parent_path() / "models" / system);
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

void check_planner_params(const std::string& planner, const Json& params) {
  if (params.is_null()) return;
  if (!params.is_object()) fail("--params", "must be a JSON object, e.g. '{\"goal_bias\":0.05}'");
  std::vector<const char*> known;
  if (planner == "sst") {
    known = {"min_steps", "max_steps", "delta_near", "delta_drain", "goal_bias", "prune_displaced"};
  } else if (planner == "ompl-sst" || planner == "ompl-rrt") {
    known = {"min_steps", "max_steps", "delta_near", "delta_drain", "goal_bias"};
  } else if (planner == "mpnet-path" || planner == "mpnet-path-nod" || planner == "mpnet-tree") {
    known = {"model",
             "delta_near",
             "delta_drain",
             "goal_bias",
             "generator_samples",
             "use_discriminator",
             "restart_after",
             "batch",
             "stage1_iterations",
             "stage2_iterations",
             "shooting_rollouts",
             "threads",
             "n_sample",
             "n_elite",
             "n_t",
             "max_it",
             "converge_r",
             "t_max",
             "step_size",
             "mu_t",
             "sigma_t"};
  } else {
    return;  // an unknown planner is reported by name where it is run
  }
  for (auto it = params.begin(); it != params.end(); ++it) {
    if (std::find(known.begin(), known.end(), it.key()) != known.end()) continue;
    std::string list;
    for (const char* k : known) list += (list.empty() ? "" : ", ") + std::string(k);
    fail("--params",
         "\"" + it.key() + "\" is not a parameter of " + planner + " (known: " + list + ")");
  }
}

PlanResult run_planner(const std::string& name, const PlanQuery& q) {
  if (!q.world) fail("planner", "no world");
  if (!is_known_planner(name)) {
    std::string known;
    for (const auto& n : planner_names()) known += (known.empty() ? "" : ", ") + n;
    fail("--planner", "unknown planner '" + name + "' (known: " + known + ")");
  }
  if (!(q.termination.time_limit_s > 0))
    fail("--time-limit", "must be positive (got " + std::to_string(q.termination.time_limit_s) + ")");
  check_planner_params(name, q.params);
  check_query_state(*q.world, q.start, "start");
  check_query_state(*q.world, q.goal, "goal");
  if (name == "sst") {
    SstSettings s;
    s.min_steps = param_or(q.params, "min_steps", -1);
    s.max_steps = param_or(q.params, "max_steps", -1);
    s.delta_near = param_or(q.params, "delta_near", -1.0);
    s.delta_drain = param_or(q.params, "delta_drain", -1.0);
    s.goal_bias = param_or(q.params, "goal_bias", 0.0);
    s.prune_displaced = param_or(q.params, "prune_displaced", true);
    return visit_system(q.world->system, [&](auto sys) {
      using S = decltype(sys);
      return solve_sst<S>(*q.world, to_state<S>(q.start), to_state<S>(q.goal), q.termination,
                          q.seed, s);
    });
  }
#ifdef MPCMPNET_HAVE_NN
  if (name == "mpnet-path" || name == "mpnet-path-nod" || name == "mpnet-tree") {
    // The model comes from --model, or from the planner parameters ({"model": PATH}, which the
    // bench records in its configuration), or is the shipped one.
    std::string model = q.model;
    if (model.empty()) model = param_or(q.params, "model", std::string());
    NeuralModels& models = cached_models(resolve_model_path(q.world->system, model), q.world->system);
    models.set_world(*q.world);
    return visit_system(q.world->system, [&](auto sys) {
      using S = decltype(sys);
      NeuralSampler<S> sampler(models);
      const MpnetSettings m = mpnet_settings_from<S>(name, q.params);
      if (name == "mpnet-tree")
        return solve_mpnet_tree<S>(*q.world, to_state<S>(q.start), to_state<S>(q.goal), sampler,
                                   q.termination, q.seed, m);
      return solve_mpnet_path<S>(*q.world, to_state<S>(q.start), to_state<S>(q.goal), sampler,
                                 q.termination, q.seed, m);
    });
  }
#endif
#ifdef MPCMPNET_HAVE_OMPL
  if (name == "ompl-sst" || name == "ompl-rrt") {
    OmplSettings s;
    s.min_steps = param_or(q.params, "min_steps", -1);
    s.max_steps = param_or(q.params, "max_steps", -1);
    s.delta_near = param_or(q.params, "delta_near", -1.0);
    s.delta_drain = param_or(q.params, "delta_drain", -1.0);
    s.goal_bias = param_or(q.params, "goal_bias", s.goal_bias);
    return solve_ompl(name, *q.world, q.start, q.goal, q.termination, q.seed, s);
  }
#endif
  std::string known;
  for (const auto& n : planner_names()) known += (known.empty() ? "" : ", ") + n;
  fail("--planner", "unknown planner '" + name + "' (known: " + known + ")");
}

}  // namespace mpcmpnet::cli
