#include "mpcmpnet/data/pairs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <tuple>

#include "mpcmpnet/core/checked.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/npy.hpp"
#include "mpcmpnet/core/rng.hpp"
#include "mpcmpnet/data/state_rows.hpp"
#include "mpcmpnet/propagate/propagate.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "mpcmpnet/world/voxel.hpp"

namespace mpcmpnet {

namespace fs = std::filesystem;

std::string ExpertDataset::hash_hex() const {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(hash));
  return buf;
}

std::uint64_t fnv1a64_files(const std::vector<std::string>& files) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  std::vector<char> buf(1 << 16);
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    if (!in) fail(f, "cannot open for hashing");
    while (in) {
      in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
      const std::streamsize n = in.gcount();
      for (std::streamsize i = 0; i < n; ++i) {
        h ^= static_cast<unsigned char>(buf[static_cast<std::size_t>(i)]);
        h *= 0x100000001b3ull;
      }
    }
  }
  return h;
}

namespace {

NpyArray read_array(const std::string& dir, const std::string& name) {
  return read_npy((fs::path(dir) / "arrays" / (name + ".npy")).string());
}

}  // namespace

ExpertDataset load_expert_dataset(const std::string& dir) {
  ExpertDataset d;
  d.dir = dir;
  const std::string manifest_path = (fs::path(dir) / "manifest.json").string();
  if (!fs::exists(manifest_path))
    fail(dir,
         "no manifest.json: not a packed dataset (run `mpcmpnet data pack --data " + dir + "`)");
  const Json m = read_json_file(manifest_path);
  try {
    d.system = m.at("system").get<std::string>();
    d.state_dim = m.at("state_dim").get<int>();
    d.control_dim = m.at("control_dim").get<int>();
  } catch (const std::exception& e) {
    fail(manifest_path, std::string("bad manifest: ") + e.what());
  }
  if (!is_known_system(d.system)) fail(manifest_path, "unknown system '" + d.system + "'");
  const auto [sys_nx, sys_nu] = visit_system(d.system, [](auto s) {
    return std::pair<int, int>(decltype(s)::kStateDim, decltype(s)::kControlDim);
  });
  if (d.state_dim != sys_nx || d.control_dim != sys_nu)
    fail(manifest_path, "state_dim " + std::to_string(d.state_dim) + " and control_dim " +
                            std::to_string(d.control_dim) + " are not " + d.system + "'s (" +
                            std::to_string(sys_nx) + ", " + std::to_string(sys_nu) + ")");
  const int nx = d.state_dim, nu = d.control_dim;
  const std::string adir = (fs::path(dir) / "arrays").string();
  const NpyArray states = read_array(dir, "states"), controls = read_array(dir, "controls"),
                 durations = read_array(dir, "durations"),
                 offsets = read_array(dir, "path_offsets"), world = read_array(dir, "path_world"),
                 problem = read_array(dir, "path_problem"), role = read_array(dir, "path_role"),
                 cost = read_array(dir, "path_cost");
  const auto S = states.as_double(), U = controls.as_double(), D = durations.as_double(),
             C = cost.as_double();
  const auto O = offsets.as_int64(), W = world.as_int64(), P = problem.as_int64(),
             R = role.as_int64();
  const std::size_t np = W.size();
  auto bad = [&](const std::string& what) { fail(adir, "inconsistent arrays: " + what); };
  if (O.size() != np + 1 || P.size() != np || R.size() != np || C.size() != np)
    bad("path array lengths differ");
  if (S.size() % nx || U.size() % std::max(nu, 1)) bad("states/controls width");
  const std::size_t ns = S.size() / nx;
  if (O.empty() || O[0] != 0 || static_cast<std::size_t>(O.back()) != ns)
    bad("path_offsets do not cover states");
  if (ns < np || D.size() != ns - np || U.size() / nu != ns - np) bad("segments != states - paths");
  // Every index is checked before any is used: a forged offset must not read past an array.
  for (std::size_t p = 0; p < np; ++p) {
    if (O[p + 1] - O[p] < 1 || O[p + 1] > static_cast<std::int64_t>(ns))
      bad("path_offsets[" + std::to_string(p + 1) + "] = " + std::to_string(O[p + 1]) +
          " is not in (" + std::to_string(O[p]) + ", " + std::to_string(ns) + "]");
    if (W[p] < 0 || W[p] > 1000000 || P[p] < 0 || P[p] > 2147483647)
      bad("path " + std::to_string(p) + " has world " + std::to_string(W[p]) + " and problem " +
          std::to_string(P[p]) + " (out of range)");
    if (R[p] != 0 && R[p] != 1) bad("path_role[" + std::to_string(p) + "] is not 0 or 1");
  }
  for (std::size_t p = 0; p < np; ++p) {
    ExpertPath e;
    e.world = static_cast<int>(W[p]);
    e.problem = static_cast<int>(P[p]);
    e.test = R[p] == 1;
    e.cost = C[p];
    const std::int64_t a = O[p], b = O[p + 1];
    if (b - a < 1) bad("empty path " + std::to_string(p));
    e.states.assign(S.begin() + a * nx, S.begin() + b * nx);
    const std::int64_t sa = a - static_cast<std::int64_t>(p),
                       sb = b - static_cast<std::int64_t>(p) - 1;
    e.controls.assign(U.begin() + sa * nu, U.begin() + sb * nu);
    e.durations.assign(D.begin() + sa, D.begin() + sb);
    d.paths.push_back(std::move(e));
  }
  std::vector<std::string> files;
  for (const auto& f : fs::directory_iterator(adir))
    if (f.path().extension() == ".npy") files.push_back(f.path().string());
  std::sort(files.begin(), files.end());
  d.hash = fnv1a64_files(files);

  const VoxelSpec spec = voxel_spec_for(d.system);
  d.voxel_shape = voxel_shape(spec);
  std::size_t cells = 1;
  for (auto s : d.voxel_shape) cells *= s;
  for (const auto& p : d.paths) {
    if (d.worlds.count(p.world)) continue;
    const std::string base = world_base((fs::path(dir) / "worlds").string(), p.world);
    World w = load_world(base + ".json");
    if (w.system != d.system)
      fail(base + ".json", "world is for '" + w.system + "', dataset for '" + d.system + "'");
    std::vector<float> vox;
    if (fs::exists(base + ".voxels.npy")) {
      const NpyArray a = read_npy(base + ".voxels.npy");
      if (a.shape != d.voxel_shape)
        fail(base + ".voxels.npy", "voxel grid has the wrong shape for " + d.system);
      vox = a.as_float();
    } else {
      vox = voxelize(w, spec);
    }
    if (vox.size() != cells) fail(base + ".voxels.npy", "voxel grid has the wrong size");
    d.worlds[p.world] = std::move(w);
    d.voxels[p.world] = std::move(vox);
  }
  return d;
}

Json PairOptions::to_json() const {
  return Json{{"generator_interval", generator_interval},
              {"discriminator_interval", discriminator_interval},
              {"goals_per_state", goals_per_state},
              {"generator_goals_per_state", generator_goals_per_state},
              {"controller_hindsight", controller_hindsight},
              {"controller_random_per_state", controller_random_per_state},
              {"collision_samples_per_path", collision_samples_per_path},
              {"unreachable_samples_per_path", unreachable_samples_per_path},
              {"penalty_time", penalty_time},
              {"far_distance", far_distance},
              {"val_fraction", val_fraction},
              {"seed", seed}};
}

PairOptions PairOptions::from_json(const Json& j, const std::string& where) {
  PairOptions o;
  if (!j.is_object()) fail(where, "pair options must be a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    const std::string what = where + ": pair option \"" + k + "\"";
    if (k == "generator_interval")
      o.generator_interval = json_field<double>(*it, what, 0, 1e4);
    else if (k == "discriminator_interval")
      o.discriminator_interval = json_field<double>(*it, what, 1e-9, 1e4);
    else if (k == "goals_per_state")
      o.goals_per_state = json_field<int>(*it, what, 0, 1e4);
    else if (k == "generator_goals_per_state")
      o.generator_goals_per_state = json_field<int>(*it, what, 0, 1e4);
    else if (k == "controller_hindsight")
      o.controller_hindsight = json_field<bool>(*it, what, 0, 1);
    else if (k == "controller_random_per_state")
      o.controller_random_per_state = json_field<int>(*it, what, 0, 1e4);
    else if (k == "collision_samples_per_path")
      o.collision_samples_per_path = json_field<int>(*it, what, 0, 1e4);
    else if (k == "unreachable_samples_per_path")
      o.unreachable_samples_per_path = json_field<int>(*it, what, 0, 1e4);
    else if (k == "penalty_time")
      o.penalty_time = json_field<double>(*it, what, 1e-9, 1e6);
    else if (k == "far_distance")
      o.far_distance = json_field<double>(*it, what, 1e-9, 1e6);
    else if (k == "val_fraction")
      o.val_fraction = json_field<double>(*it, what, 0, 0.99);
    else if (k == "seed")
      o.seed = json_field<std::uint64_t>(*it, what, 0, 9.2e18);
    else
      fail(where, "unknown pair option '" + k + "'");
  }
  return o;
}

PairOptions resolve_pair_options(const std::string& system, PairOptions o) {
  if (!is_known_system(system)) fail("", "unknown system '" + system + "'");
  // The system's defaults (its file states them).
  const auto [g_interval, d_interval, far] = visit_system(system, [](auto s) {
    using S = decltype(s);
    return std::tuple<double, double, double>(
        S::kGeneratorPairInterval, S::kDiscriminatorPairInterval, S::kMinStartGoalSeparation);
  });
  if (o.generator_interval < 0) o.generator_interval = g_interval;
  if (o.discriminator_interval < 0) o.discriminator_interval = d_interval;
  if (o.discriminator_interval <= 0) fail("discriminator_interval", "must be positive");
  if (o.far_distance < 0) o.far_distance = far;
  if (o.val_fraction < 0 || o.val_fraction >= 1) fail("val_fraction", "must be in [0, 1)");
  if (o.goals_per_state < 0) fail("goals_per_state", "must be >= 0");
  if (o.generator_goals_per_state < 0) fail("generator_goals_per_state", "must be >= 0");
  return o;
}

bool is_validation_path(int world, int problem, const PairOptions& o) {
  const std::uint64_t h = derive_seed(
      o.seed ^ 0x5a17u, {static_cast<std::uint64_t>(world), static_cast<std::uint64_t>(problem)});
  return static_cast<double>(h >> 11) * 0x1.0p-53 < o.val_fraction;
}

namespace {

// Calls use(j) for `n` distinct indices j drawn from [first, end) (all of them, in order, when
// n is 0 or the range has at most n): partial Fisher–Yates, so each draw is one uniform_int.
template <class Use>
void pick_later(Rng& rng, std::size_t first, std::size_t end, int n, Use&& use) {
  if (first >= end) return;
  if (n == 0 || end - first <= static_cast<std::size_t>(n)) {
    for (std::size_t j = first; j < end; ++j) use(j);
    return;
  }
  std::vector<std::size_t> js;
  for (std::size_t j = first; j < end; ++j) js.push_back(j);
  for (int c = 0; c < n; ++c) {
    const auto r =
        static_cast<std::size_t>(rng.uniform_int(c, static_cast<std::int64_t>(js.size()) - 1));
    std::swap(js[static_cast<std::size_t>(c)], js[r]);
    use(js[static_cast<std::size_t>(c)]);
  }
}

// The path at every integration step, from the stored start of each segment, and the dense
// indices of the stored nodes.
template <System S>
struct Dense {
  std::vector<typename S::State> states;
  std::vector<int> node_index;
};

template <System S>
Dense<S> densify(const ExpertPath& p, const World& w) {
  using State = typename S::State;
  using Control = typename S::Control;
  const int nx = S::kStateDim, nu = S::kControlDim;
  const int nseg = p.segments();
  if (static_cast<int>(p.states.size()) != (nseg + 1) * nx ||
      static_cast<int>(p.controls.size()) != nseg * nu)
    fail("path w" + std::to_string(p.world) + " p" + std::to_string(p.problem),
         "inconsistent lengths");
  Dense<S> d;
  d.states.push_back(state_row<S>(p.states, 0));
  d.node_index.push_back(0);
  for (int k = 0; k < nseg; ++k) {
    State x = state_row<S>(p.states, static_cast<std::size_t>(k));
    Control u;
    for (int i = 0; i < nu; ++i) u[i] = p.controls[static_cast<std::size_t>(k * nu + i)];
    const int steps =
        static_cast<int>(std::lround(p.durations[static_cast<std::size_t>(k)] / S::kDt));
    const int done =
        propagate_visit<S>(x, u, steps, w, [&](const State& s) { d.states.push_back(s); });
    if (done != steps)
      fail("path w" + std::to_string(p.world) + " p" + std::to_string(p.problem),
           "segment " + std::to_string(k) + " does not replay (invalid after " +
               std::to_string(done) + " steps)");
    // Keep the stored node (bit-identical replay expected; the stored value is authoritative).
    d.states.back() = state_row<S>(p.states, static_cast<std::size_t>(k + 1));
    d.node_index.push_back(static_cast<int>(d.states.size()) - 1);
  }
  return d;
}

// Dense indices of the states kept every `interval` seconds, plus the last.
inline std::vector<std::size_t> keep_every(std::size_t last, double interval, double dt) {
  std::vector<std::size_t> idx;
  const auto every = static_cast<std::size_t>(std::max(1L, std::lround(interval / dt)));
  for (std::size_t i = 0; i < last; i += every) idx.push_back(i);
  idx.push_back(last);
  return idx;
}

// The generator's waypoints (dense indices): every generator_interval, or the stored nodes.
template <System S>
std::vector<std::size_t> generator_waypoints(const Dense<S>& d, const PairOptions& o) {
  if (o.generator_interval > 0)
    return keep_every(d.states.size() - 1, o.generator_interval, S::kDt);
  return {d.node_index.begin(), d.node_index.end()};
}

template <System S>
void path_pairs(const ExpertPath& p, const World& w, const PairOptions& o, std::uint64_t rng_seed,
                PairSet& out) {
  using State = typename S::State;
  const int nseg = p.segments();
  const Dense<S> dn = densify<S>(p, w);
  if (nseg < 1) return;
  const State goal = state_row<S>(p.states, static_cast<std::size_t>(nseg));
  const std::vector<State>& dense = dn.states;
  const std::size_t last = dense.size() - 1;
  const double total = static_cast<double>(last) * S::kDt;
  auto keep_every_d = [&](double interval) { return keep_every(last, interval, S::kDt); };

  // Generator pairs.
  const std::vector<std::size_t> gi = generator_waypoints<S>(dn, o);
  for (std::size_t k = 0; k + 1 < gi.size(); ++k) {
    push_canonical<S>(out.g_state, dense[gi[k]]);
    push_canonical<S>(out.g_goal, goal);
    push_canonical<S>(out.g_target, dense[gi[k + 1]]);
    out.g_world.push_back(p.world);
  }
  // Goal augmentation: a sub-path of a near-optimal path is near-optimal, so the expert's next
  // state is also its next state towards any later waypoint (its own stream of draws, so the D
  // pairs below do not depend on it).
  if (o.generator_goals_per_state > 0) {
    Rng grng(derive_seed(rng_seed, {0x47}));
    for (std::size_t k = 0; k + 2 < gi.size(); ++k)
      pick_later(grng, k + 1, gi.size() - 1, o.generator_goals_per_state, [&](std::size_t j) {
        push_canonical<S>(out.g_state, dense[gi[k]]);
        push_canonical<S>(out.g_goal, dense[gi[j]]);
        push_canonical<S>(out.g_target, dense[gi[k + 1]]);
        out.g_world.push_back(p.world);
      });
  }

  // Controller pairs: the expert's control at each generator waypoint and the time it holds
  // it from there (to the segment's stored end node); goals augmented from their own stream.
  {
    std::size_t seg = 0;
    // The expert's segment that waypoint k lies in (k increasing).
    auto seg_of = [&](std::size_t k) {
      while (dn.node_index[seg + 1] <= static_cast<int>(gi[k])) ++seg;
      return seg;
    };
    auto push_c = [&](const State& x, const State& g, const typename S::Control& u, double hold) {
      push_canonical<S>(out.c_state, x);
      push_canonical<S>(out.c_goal, g);
      out.c_target.insert(out.c_target.end(), u.begin(), u.end());
      out.c_target.push_back(hold);
      out.c_world.push_back(p.world);
    };
    // Waypoint k's pair towards g: the expert's control there, held to its segment's end node.
    auto add_c = [&](std::size_t k, const State& g) {
      const std::size_t sg = seg_of(k);
      typename S::Control u;
      for (int j = 0; j < S::kControlDim; ++j)
        u[static_cast<std::size_t>(j)] =
            p.controls[sg * static_cast<std::size_t>(S::kControlDim) + static_cast<std::size_t>(j)];
      push_c(dense[gi[k]], g, u,
             static_cast<double>(dn.node_index[sg + 1] - static_cast<int>(gi[k])) * S::kDt);
    };
    Rng crng(derive_seed(rng_seed, {0x43}));
    for (std::size_t k = 0; k + 1 < gi.size(); ++k) {
      if (o.controller_hindsight) {
        add_c(k, dense[static_cast<std::size_t>(dn.node_index[seg_of(k) + 1])]);
        for (int r = 0; r < o.controller_random_per_state; ++r) {
          // A random control held for a random SST duration; its valid prefix is the label.
          State x = dense[gi[k]];
          const typename S::Control u = sample_control<S>(crng);
          const int steps = static_cast<int>(crng.uniform_int(S::kSstMinSteps, S::kSstMaxSteps));
          const int n = propagate<S>(x, u, steps, w);
          if (n >= 1) push_c(dense[gi[k]], x, u, n * S::kDt);
        }
        continue;
      }
      add_c(k, goal);
      if (o.generator_goals_per_state > 0 && k + 2 < gi.size())
        pick_later(crng, k + 1, gi.size() - 1, o.generator_goals_per_state,
                   [&](std::size_t j) { add_c(k, dense[gi[j]]); });
    }
  }

  // Discriminator pairs with goal augmentation.
  Rng rng(rng_seed);
  const std::vector<std::size_t> di = keep_every_d(o.discriminator_interval);
  auto add_d = [&](const State& x, const State& g, double label, PairKind kind) {
    push_canonical<S>(out.d_state, x);
    push_canonical<S>(out.d_goal, g);
    out.d_label.push_back(label);
    out.d_world.push_back(p.world);
    out.d_kind.push_back(kind);
  };
  const std::size_t m = di.size();
  for (std::size_t i = 0; i + 1 < m; ++i) {
    const double ti = static_cast<double>(di[i]) * S::kDt;
    add_d(dense[di[i]], goal, total - ti, PairKind::kPath);
    // Later waypoints j in (i, m-1) as goals.
    pick_later(rng, i + 1, m - 1, o.goals_per_state, [&](std::size_t j) {
      add_d(dense[di[i]], dense[di[j]], static_cast<double>(di[j] - di[i]) * S::kDt,
            PairKind::kAugmented);
    });
  }
  add_d(goal, goal, 0.0, PairKind::kPath);  // at the goal: time-to-go 0

  // Penalty samples.
  for (int c = 0; c < o.collision_samples_per_path; ++c) {
    for (int tries = 0; tries < 5000; ++tries) {
      const State x = S::sample_state(rng);
      if (S::in_bounds(x) && S::collides(x, w)) {
        add_d(x, goal, o.penalty_time, PairKind::kCollision);
        break;
      }
    }
  }
  for (int c = 0; c < o.unreachable_samples_per_path; ++c) {
    for (int tries = 0; tries < 5000; ++tries) {
      const State x = S::sample_state(rng);
      if (is_valid<S>(x, w) && S::distance(x, goal) > o.far_distance) {
        add_d(x, goal, o.penalty_time, PairKind::kUnreachable);
        break;
      }
    }
  }
}

}  // namespace

void append_path_pairs(const std::string& system, const ExpertPath& p, const World& world,
                       const PairOptions& o, std::uint64_t rng_seed, PairSet& out) {
  visit_system(system, [&](auto s) {
    using S = decltype(s);
    out.state_dim = S::kStateDim;
    out.control_dim = S::kControlDim;
    path_pairs<S>(p, world, o, rng_seed, out);
  });
}

GeneratorTrack generator_track(const std::string& system, const ExpertPath& p, const World& world,
                               const PairOptions& o) {
  GeneratorTrack t;
  visit_system(system, [&](auto s) {
    using S = decltype(s);
    const Dense<S> d = densify<S>(p, world);
    t.state_dim = S::kStateDim;
    for (auto x : d.states) push_canonical<S>(t.dense, x);
    t.waypoints = generator_waypoints<S>(d, o);
  });
  return t;
}

Json TrainingPairs::summary() const {
  auto counts = [](const PairSet& s) {
    std::size_t k[4] = {0, 0, 0, 0};
    for (PairKind x : s.d_kind) ++k[static_cast<int>(x)];
    return Json{{"generator", s.generator_size()},
                {"controller", s.controller_size()},
                {"discriminator", s.discriminator_size()},
                {"d_path", k[0]},
                {"d_augmented", k[1]},
                {"d_collision", k[2]},
                {"d_unreachable", k[3]}};
  };
  return Json{{"options", options.to_json()}, {"train_paths", train_paths},
              {"val_paths", val_paths},       {"skipped_paths", skipped_paths},
              {"train", counts(train)},       {"val", counts(val)}};
}

TrainingPairs make_training_pairs(const ExpertDataset& d, const PairOptions& opts) {
  TrainingPairs t;
  PairOptions o = resolve_pair_options(d.system, opts);
  if (o.penalty_time < 0) {
    double mx = 0;
    for (const auto& p : d.paths)
      if (!p.test) mx = std::max(mx, p.cost);
    o.penalty_time = mx > 0 ? 2.0 * mx : 100.0;
  }
  t.options = o;
  t.train.state_dim = t.val.state_dim = d.state_dim;
  t.train.control_dim = t.val.control_dim = d.control_dim;
  for (const auto& p : d.paths) {
    if (p.test) continue;
    const bool val = is_validation_path(p.world, p.problem, o);
    const std::uint64_t seed = derive_seed(
        o.seed, {static_cast<std::uint64_t>(p.world), static_cast<std::uint64_t>(p.problem), 77});
    PairOptions po = o;
    if (val) po.generator_goals_per_state = 0;  // G's validation loss stays comparable
    PairSet tmp;
    try {
      append_path_pairs(d.system, p, d.worlds.at(p.world), po, seed, tmp);
    } catch (const Error& e) {
      std::fprintf(stderr, "mpcmpnet: warning: skipping a path: %s\n", e.what());
      ++t.skipped_paths;
      continue;
    }
    PairSet& dst = val ? t.val : t.train;
    auto app = [](auto& a, const auto& b) { a.insert(a.end(), b.begin(), b.end()); };
    app(dst.g_state, tmp.g_state);
    app(dst.g_goal, tmp.g_goal);
    app(dst.g_target, tmp.g_target);
    app(dst.g_world, tmp.g_world);
    app(dst.c_state, tmp.c_state);
    app(dst.c_goal, tmp.c_goal);
    app(dst.c_target, tmp.c_target);
    app(dst.c_world, tmp.c_world);
    app(dst.d_state, tmp.d_state);
    app(dst.d_goal, tmp.d_goal);
    app(dst.d_label, tmp.d_label);
    app(dst.d_world, tmp.d_world);
    app(dst.d_kind, tmp.d_kind);
    ++(val ? t.val_paths : t.train_paths);
  }
  return t;
}

void write_pairs_npy(const TrainingPairs& pairs, const std::string& dir) {
  for (const auto* part : {&pairs.train, &pairs.val}) {
    const std::string sub = (fs::path(dir) / (part == &pairs.train ? "train" : "val")).string();
    fs::create_directories(sub);
    const std::size_t nx = static_cast<std::size_t>(part->state_dim);
    const std::size_t ng = part->generator_size(), nd = part->discriminator_size();
    write_npy(sub + "/g_state.npy", {ng, nx}, part->g_state);
    write_npy(sub + "/g_goal.npy", {ng, nx}, part->g_goal);
    write_npy(sub + "/g_target.npy", {ng, nx}, part->g_target);
    write_npy(sub + "/g_world.npy", {ng},
              std::vector<std::int64_t>(part->g_world.begin(), part->g_world.end()));
    write_npy(sub + "/d_state.npy", {nd, nx}, part->d_state);
    write_npy(sub + "/d_goal.npy", {nd, nx}, part->d_goal);
    write_npy(sub + "/d_label.npy", {nd}, part->d_label);
    write_npy(sub + "/d_world.npy", {nd},
              std::vector<std::int64_t>(part->d_world.begin(), part->d_world.end()));
    std::vector<std::int64_t> kind;
    for (PairKind k : part->d_kind) kind.push_back(static_cast<std::int64_t>(k));
    write_npy(sub + "/d_kind.npy", {nd}, kind);
  }
  write_file_atomic((fs::path(dir) / "pairs.json").string(), pairs.summary().dump(1) + "\n");
}

}  // namespace mpcmpnet
