// Every generic capability over every registered system (docs/ARCHITECTURE.md, "How to add a
// system"): the worlds of every family and their voxel grids, problems, simulation, every
// planner on one problem (plans verified), expert data, training pairs, a tiny model trained,
// loaded and planned with, and pictures. A system added to the type list runs all of it.
#include <gtest/gtest.h>

#include <filesystem>

#include "mpcmpnet/core/npy.hpp"
#include "mpcmpnet/data/expert.hpp"
#include "mpcmpnet/data/pairs.hpp"
#include "mpcmpnet/nn/models.hpp"
#include "mpcmpnet/nn/train.hpp"
#include "mpcmpnet/plan/verify.hpp"
#include "mpcmpnet/planning/planning.hpp"
#include "mpcmpnet/problems/problems.hpp"
#include "mpcmpnet/viz/render.hpp"
#include "mpcmpnet/world/generate.hpp"
#include "mpcmpnet/world/voxel.hpp"
#include "planning_fixture.hpp"
#include "systems_fixture.hpp"

namespace {

using namespace mpcmpnet;
namespace fs = std::filesystem;

template <class S>
class CompletenessTest : public ::testing::Test {};
TYPED_TEST_SUITE(CompletenessTest, AllSystems, SystemNames);

const Json kTinyArchitecture = Json::parse(R"({
  "encoder": {"convs": [{"out": 4, "kernel": 6, "stride": 2}], "fc": [16, 8]},
  "generator": {"type": "mlp", "hidden": [32, 32], "activation": "prelu", "dropout": 0.5,
                "dropout_layers": [0, 1]},
  "discriminator": {"type": "residual", "hidden": [32, 16], "activation": "leaky_relu"}})");

// A training record of random valid controls from a valid state (a path, if not an expert's).
template <class S>
Json rollout_record(const World& w, int problem, Rng& r) {
  while (true) {
    typename S::State x;
    do x = S::sample_state(r);
    while (!is_valid<S>(x, w));
    Json states = Json::array({x}), controls = Json::array(), durations = Json::array();
    double cost = 0;
    for (int tries = 0; tries < 200 && controls.size() < 4; ++tries) {
      const auto u = sample_control<S>(r);
      typename S::State y = x;
      if (propagate<S>(y, u, S::kSstMaxSteps, w) != S::kSstMaxSteps) continue;
      x = y;
      states.push_back(x);
      controls.push_back(u);
      durations.push_back(S::kSstMaxSteps * S::kDt);
      cost += S::kSstMaxSteps * S::kDt;
    }
    if (controls.size() < 2) continue;
    return {{"world", w.id},          {"problem", problem}, {"role", "train"},
            {"solved", true},         {"states", states},   {"controls", controls},
            {"durations", durations}, {"cost", cost},       {"start", states.front()},
            {"goal", states.back()}};
  }
}

TYPED_TEST(CompletenessTest, EveryCapabilityRunsOnTheSystem) {
  using S = TypeParam;
  const std::string sys = S::kName;
  const test_support::TempDir scratch("mpcmpnet_completeness_" + sys);
  const fs::path dir = scratch.path;
  fs::create_directories(dir / "worlds");

  // Worlds: the standard family and every other one, with the system's voxel grid.
  const World w = generate_world(sys, 0);
  EXPECT_EQ(w.system, sys);
  for (const WorldFamily& f : kWorldFamilies)
    EXPECT_EQ(generate_world(sys, f.first_id, f.seed).split, f.name);
  const auto shape = voxel_shape(voxel_spec_for(sys));
  std::size_t cells = 1;
  for (auto c : shape) cells *= c;
  const std::vector<float> voxels = voxelize(w, voxel_spec_for(sys));
  ASSERT_EQ(voxels.size(), cells);
  save_world((dir / "worlds" / "world_00.json").string(), w);
  write_npy((dir / "worlds" / "world_00.voxels.npy").string(), shape, voxels);

  // Problems: valid, apart by the system's rule.
  const std::vector<Problem> problems = generate_problems(w, 3, kDefaultProblemSeed);
  ASSERT_EQ(problems.size(), 3u);
  for (const Problem& p : problems) {
    EXPECT_NO_THROW(check_query_state(w, p.start, "start"));
    EXPECT_NO_THROW(check_query_state(w, p.goal, "goal"));
  }

  // Simulation: a constant control from the rest state stays in bounds or stops at a collision.
  Rng r(3);
  typename S::State x = S::rest_state();
  const int steps = propagate<S>(x, sample_control<S>(r), 50, empty_world<S>());
  EXPECT_GE(steps, 0);
  EXPECT_TRUE(S::in_bounds(x) || steps < 50);

  // Every planner on a problem solvable by construction; every plan verifies and draws.
  const auto [a, b] = reachable_problem<S>(w, 11);
  const std::string shipped = (fs::path(MPCMPNET_SOURCE_DIR) / "models" / sys).string();
  for (const std::string& planner : planner_names()) {
    SCOPED_TRACE(planner);
    PlanQuery q;
    q.world = &w;
    q.start.assign(a.begin(), a.end());
    q.goal.assign(b.begin(), b.end());
    // OMPL's planners are the baselines: they may not solve within their limit.
    const bool baseline = planner.starts_with("ompl");
    q.termination.time_limit_s = baseline ? 3 : 20;
    if (planner.starts_with("mpnet") && !planner.ends_with("-nolearn")) q.model = shipped;
    q.threads = 1;
    const PlanResult res = run_planner(planner, q);
    if (!baseline) expect_verified_plan<S>(w, a, b, res, planner.c_str());
    if (!res.solved) continue;
    const Plan plan =
        make_plan(sys, w, "", q.start, q.goal, S::kGoalRadius, S::kDt, res, planner, 1);
    EXPECT_TRUE(verify_plan(plan).valid);
    EXPECT_NE(render_svg(w, &plan).find("<svg"), std::string::npos);
  }

  // Expert data by the system's rules (a small budget), then rollout paths beside it, packed.
  GenerateOptions g;
  g.worlds_dir = (dir / "worlds").string();
  g.out_dir = (dir / "data").string();
  g.split = "seen";
  g.role = "train";
  g.problems_per_world = 2;
  // Tasks are problem-major over the ten seen worlds: every tenth is world 0's, the one here.
  g.shard_index = 0;
  g.shard_count = kSeenWorlds;
  g.threads = 1;
  g.progress = false;
  g.config.system = sys;
  g.config.iterations = std::max<std::int64_t>(2000, S::kExpertIterations / 20);
  const GenerateSummary gs = generate_expert_data(g);
  EXPECT_EQ(gs.tasks, 2);
  for (int k = 0; k < 12; ++k) {
    const ExpertTask t{0, kFirstTrainingProblemId + 100 + k, "train"};
    write_file_atomic(record_path(g.out_dir, t), rollout_record<S>(w, t.problem_id, r).dump());
  }
  pack_dataset(g.out_dir);
  const ExpertDataset ds = load_expert_dataset(g.out_dir);
  EXPECT_GE(ds.paths.size(), 12u);
  const TrainingPairs pairs = make_training_pairs(ds, resolve_pair_options(sys, PairOptions{}));
  EXPECT_GT(pairs.train.generator_size(), 0u) << pairs.summary().dump();
  EXPECT_GT(pairs.train.discriminator_size(), 0u) << pairs.summary().dump();

  // A tiny model: trained, saved, loaded without libtorch's help, and planned with.
  TrainOptions o;
  o.system = sys;
  o.data_dir = g.out_dir;
  o.out_dir = (dir / "model").string();
  o.epochs = 1;
  o.batch = 64;
  o.architecture = kTinyArchitecture;
  o.pairs.val_fraction = 0.25;
  o.progress = false;
  EXPECT_EQ(train_models(o).epochs_done, 1);
  const NeuralModels m = NeuralModels::load(o.out_dir, sys);
  EXPECT_TRUE(m.fast_inference());
  PlanQuery q;
  q.world = &w;
  q.start.assign(a.begin(), a.end());
  q.goal.assign(b.begin(), b.end());
  q.termination.time_limit_s = 20;
  q.model = o.out_dir;
  q.threads = 1;
  expect_verified_plan<S>(w, a, b, run_planner("mpnet-tree", q), "mpnet-tree (tiny model)");
}

}  // namespace
