// Generator pairs from G + CEM chains (include/mpcmpnet/nn/dagger.hpp).
#include "mpcmpnet/nn/dagger.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "mpcmpnet/core/checked.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/npy.hpp"
#include "mpcmpnet/core/rng.hpp"
#include "mpcmpnet/data/state_rows.hpp"
#include "mpcmpnet/nn/chain.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet {

namespace fs = std::filesystem;

namespace {

inline constexpr const char* kDaggerFormat = "mpcmpnet-dagger-v1";

template <System S>
void aggregate(const ExpertDataset& d, NeuralModels& models, const PairOptions& po,
               const CemSettings& cem, const DaggerOptions& o, DaggerResult& r) {
  using State = typename S::State;
  r.pairs.state_dim = S::kStateDim;
  std::vector<double> offsets;
  int last_world = -1, eligible = 0;
  for (const ExpertPath& p : d.paths) {
    if (o.paths > 0 && r.paths >= o.paths) break;
    if (p.test || p.segments() < 1 || is_validation_path(p.world, p.problem, po)) continue;
    if (eligible++ % o.shards != o.shard) continue;
    ++r.paths;
    const World& w = d.worlds.at(p.world);
    if (p.world != last_world) models.set_world(d.voxels.at(p.world)), last_world = p.world;
    const GeneratorTrack track = generator_track(d.system, p, w, po);
    const std::size_t n = track.dense.size() / S::kStateDim;
    const State goal = state_row<S>(track.dense, n - 1);
    // The label of x, from the path's state nearest to x, searched every 0.02 s of the path
    // (every step where the integration step is 0.02 s, every 10th where it is 0.002 s).
    const auto stride = static_cast<std::size_t>(std::max(1L, std::lround(0.02 / S::kDt)));
    const auto ahead = static_cast<std::size_t>(std::lround(po.generator_interval / S::kDt));
    const bool lookahead = o.label == DaggerLabel::kLookahead && ahead > 0;
    const auto label = [&](const State& x, double& offset) {
      std::size_t best = 0;
      offset = S::distance(x, state_row<S>(track.dense, 0));
      for (std::size_t i = stride; i < n; i += stride) {
        const double di = S::distance(x, state_row<S>(track.dense, i));
        if (di < offset) offset = di, best = i;
      }
      if (lookahead) return state_row<S>(track.dense, std::min(n - 1, best + ahead));
      const auto next = std::upper_bound(track.waypoints.begin(), track.waypoints.end(), best);
      return state_row<S>(track.dense, next == track.waypoints.end() ? n - 1 : *next);
    };
    const int max_links = o.chain_factor * p.segments() + 10;
    for (int c = 0; c < o.chains_per_path; ++c) {
      ++r.chains;
      Rng rng(derive_seed(
          o.seed, {static_cast<std::uint64_t>(p.world), static_cast<std::uint64_t>(p.problem),
                   static_cast<std::uint64_t>(c)}));
      const ChainOutcome chain =
          run_chain<S>(w, models, state_row<S>(track.dense, 0), goal, cem, o.goal_bias, max_links,
                       rng, [&](const State& x, int) {
                         double offset = 0;
                         const State target = label(x, offset);
                         if (o.max_offset >= 0 && offset > o.max_offset) {
                           ++r.far;
                           return;
                         }
                         push_canonical<S>(r.pairs.g_state, x);
                         push_canonical<S>(r.pairs.g_goal, goal);
                         push_canonical<S>(r.pairs.g_target, target);
                         r.pairs.g_world.push_back(p.world);
                         offsets.push_back(offset);
                       });
      r.links += chain.links;
      r.reached_goal += chain.reached;
      r.stuck += chain.stuck;
    }
  }
  if (!offsets.empty()) {
    std::nth_element(offsets.begin(), offsets.begin() + offsets.size() / 2, offsets.end());
    r.median_offset = offsets[offsets.size() / 2];
  }
}

}  // namespace

Json DaggerResult::summary() const {
  return Json{{"paths", paths},
              {"chains", chains},
              {"links", links},
              {"pairs", pairs.generator_size()},
              {"reached_goal", reached_goal},
              {"stuck", stuck},
              {"far", far},
              {"median_offset", median_offset}};
}

PairOptions trained_generator_pair_options(const NeuralModels& models, const std::string& system,
                                           const std::string& where) {
  PairOptions o;
  const Json& m = models.metadata();
  if (m.contains("pairs") && m["pairs"].contains("options"))
    o = PairOptions::from_json(m["pairs"]["options"], where);
  o.collision_samples_per_path = 0;
  o.unreachable_samples_per_path = 0;
  o.generator_goals_per_state = 0;
  if (o.penalty_time < 0) o.penalty_time = 1;  // no penalty pairs; resolve needs a value
  return resolve_pair_options(system, o);
}

DaggerResult aggregate_generator_pairs(const ExpertDataset& d, NeuralModels& models,
                                       const PairOptions& pairs, const CemSettings& cem,
                                       const DaggerOptions& o) {
  if (o.shards < 1 || o.shard < 0 || o.shard >= o.shards)
    fail("--shard", "must be k/K with 0 <= k < K");
  if (o.chains_per_path < 1) fail("--chains", "must be at least 1");
  if (o.chain_factor < 1) fail("--chain-factor", "must be at least 1");
  if (models.state_dim() != d.state_dim)
    fail(d.dir, "the model's state dimension is not the dataset's");
  DaggerResult r;
  visit_system(d.system, [&](auto s) { aggregate<decltype(s)>(d, models, pairs, cem, o, r); });
  return r;
}

void write_generator_pairs(const std::string& dir, const std::string& system, const DaggerResult& r,
                           const Json& meta) {
  fs::create_directories(dir);
  const PairSet& p = r.pairs;
  const std::size_t n = p.generator_size(), nx = static_cast<std::size_t>(p.state_dim);
  // dagger.json last: a folder without it (a run killed while writing) is refused when read.
  fs::remove(fs::path(dir) / "dagger.json");
  write_npy(dir + "/g_state.npy", {n, nx}, p.g_state);
  write_npy(dir + "/g_goal.npy", {n, nx}, p.g_goal);
  write_npy(dir + "/g_target.npy", {n, nx}, p.g_target);
  write_npy(dir + "/g_world.npy", {n},
            std::vector<std::int64_t>(p.g_world.begin(), p.g_world.end()));
  Json j = meta.is_object() ? meta : Json::object();
  j["format"] = kDaggerFormat;
  j["system"] = system;
  j["counts"] = r.summary();
  write_file_atomic(dir + "/dagger.json", j.dump(1) + "\n");
}

PairSet read_generator_pairs(const std::string& dir, const std::string& system, Json* meta) {
  const std::string mf = (fs::path(dir) / "dagger.json").string();
  if (!fs::exists(mf)) fail(dir, "no dagger.json: not a finished `mpcmpnet dagger` folder");
  const Json j = read_json_file(mf);
  if (!j.is_object() || j.value("format", std::string()) != kDaggerFormat)
    fail(mf, std::string("not a ") + kDaggerFormat + " file");
  if (j.value("system", std::string()) != system)
    fail(mf, "pairs are for '" + j.value("system", std::string()) + "', training is for '" +
                 system + "'");
  if (!is_known_system(system)) fail(mf, "unknown system '" + system + "'");
  const int nx = visit_system(system, [](auto s) { return decltype(s)::kStateDim; });
  PairSet p;
  p.state_dim = nx;
  const auto rows = [&](const char* name, std::vector<double>& out) {
    const std::string f = dir + "/" + name;
    const NpyArray a = read_npy(f);
    if (a.shape.size() != 2 || a.shape[1] != static_cast<std::size_t>(nx))
      fail(f, "must be an N × " + std::to_string(nx) + " array");
    out = a.as_double();
    for (double v : out)
      if (!std::isfinite(v)) fail(f, "holds a value that is not finite");
    return a.shape[0];
  };
  const std::size_t n = rows("g_state.npy", p.g_state);
  if (rows("g_goal.npy", p.g_goal) != n || rows("g_target.npy", p.g_target) != n)
    fail(dir, "g_state, g_goal and g_target have different lengths");
  const NpyArray w = read_npy(dir + "/g_world.npy");
  if (w.shape.size() != 1 || w.shape[0] != n) fail(dir + "/g_world.npy", "must hold N world ids");
  for (std::int64_t id : w.as_int64()) {
    if (id < 0 || id > 1000000) fail(dir + "/g_world.npy", "world id out of range");
    p.g_world.push_back(static_cast<int>(id));
  }
  if (meta) *meta = j;
  return p;
}

}  // namespace mpcmpnet
