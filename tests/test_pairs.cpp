// Training pairs (docs/NETWORKS.md) on hand-made paths with hand-computed pairs and labels.
#include <gtest/gtest.h>

#include <functional>

#include <cmath>
#include <filesystem>

#include "mpcmpnet/core/npy.hpp"
#include "mpcmpnet/data/expert.hpp"
#include "mpcmpnet/data/pairs.hpp"
#include "mpcmpnet/propagate/propagate.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "mpcmpnet/world/voxel.hpp"
#include "temp_dir.hpp"

using namespace mpcmpnet;
namespace fs = std::filesystem;

namespace {

// Car straight along +x: 1.0 s at v = 1 then 0.5 s at v = 1 (x: 0 → 1 → 1.5), y = θ = 0.
ExpertPath straight_car_path(const World& w) {
  ExpertPath p;
  p.world = 0;
  p.problem = 1000;
  Car::State x{0, 0, 0};
  p.states.assign(x.begin(), x.end());
  for (double d : {1.0, 0.5}) {
    const Car::Control u{1.0, 0.0};
    const int steps = static_cast<int>(std::lround(d / Car::kDt));
    EXPECT_EQ(propagate<Car>(x, u, steps, w), steps);
    p.states.insert(p.states.end(), x.begin(), x.end());
    p.controls.insert(p.controls.end(), u.begin(), u.end());
    p.durations.push_back(d);
    p.cost += d;
  }
  return p;
}

World car_world() {
  return make_world("car", 8.0, {{20.0, 30.0, 0.0}});
}

PairOptions exact_options() {
  PairOptions o;
  o.goals_per_state = 0;  // all later waypoints
  o.collision_samples_per_path = 0;
  o.unreachable_samples_per_path = 0;
  o.penalty_time = 50;
  return resolve_pair_options("car", o);
}

}  // namespace

TEST(Pairs, Defaults) {
  const PairOptions c = resolve_pair_options("cartpole", {});
  EXPECT_DOUBLE_EQ(c.generator_interval, 0.4);
  EXPECT_DOUBLE_EQ(c.discriminator_interval, 0.2);
  EXPECT_DOUBLE_EQ(resolve_pair_options("car", {}).generator_interval, 1.0);
  EXPECT_DOUBLE_EQ(resolve_pair_options("acrobot", {}).generator_interval, 0.0);
  EXPECT_DOUBLE_EQ(resolve_pair_options("quadrotor", {}).discriminator_interval, 0.1);
  EXPECT_THROW(resolve_pair_options("boat", {}), Error);
}

TEST(Pairs, GeneratorEverySecondOnCar) {
  const World w = car_world();
  const ExpertPath p = straight_car_path(w);
  PairSet s;
  append_path_pairs("car", p, w, exact_options(), 1, s);  // car default: 1.0 s
  ASSERT_EQ(s.generator_size(), 2u);
  const double expect_x[2][2] = {{0.0, 1.0}, {1.0, 1.5}};
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(s.g_state[k * 3], expect_x[k][0], 1e-9);
    EXPECT_NEAR(s.g_target[k * 3], expect_x[k][1], 1e-9);
    EXPECT_NEAR(s.g_goal[k * 3], 1.5, 1e-9);
    EXPECT_NEAR(s.g_target[k * 3 + 1], 0.0, 1e-12);
    EXPECT_EQ(s.g_world[k], 0);
  }
}

TEST(Pairs, GeneratorIntervalAndRawNodes) {
  const World w = car_world();
  const ExpertPath p = straight_car_path(w);
  PairOptions o = exact_options();
  o.generator_interval = 0.4;  // kept at 0, 0.4, 0.8, 1.2 and the end 1.5
  PairSet s;
  append_path_pairs("car", p, w, o, 1, s);
  ASSERT_EQ(s.generator_size(), 4u);
  const double xs[5] = {0, 0.4, 0.8, 1.2, 1.5};
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(s.g_state[k * 3], xs[k], 1e-9);
    EXPECT_NEAR(s.g_target[k * 3], xs[k + 1], 1e-9);
  }
  o.generator_interval = 0;  // raw nodes
  PairSet r;
  append_path_pairs("car", p, w, o, 1, r);
  ASSERT_EQ(r.generator_size(), 2u);
  EXPECT_EQ(r.g_target[0], p.states[3]);  // exactly the stored node
  EXPECT_EQ(r.g_target[3], p.states[6]);
}

// The generator's track (what dagger labels with): its waypoints are the G pairs' states, the
// dense path runs at every integration step from the start to the goal.
TEST(Pairs, GeneratorTrackMatchesTheGeneratorPairs) {
  const World w = car_world();
  const ExpertPath p = straight_car_path(w);
  for (double interval : {0.4, 0.0}) {
    PairOptions o = exact_options();
    o.generator_interval = interval;
    const PairOptions r = resolve_pair_options("car", o);
    PairSet s;
    append_path_pairs("car", p, w, r, 1, s);
    const GeneratorTrack t = generator_track("car", p, w, r);
    ASSERT_EQ(t.state_dim, 3);
    const std::size_t n = t.dense.size() / 3;
    EXPECT_EQ(n, static_cast<std::size_t>(std::lround(1.5 / Car::kDt)) + 1);
    ASSERT_EQ(t.waypoints.size(), s.generator_size() + 1) << interval;
    EXPECT_EQ(t.waypoints.front(), 0u);
    EXPECT_EQ(t.waypoints.back(), n - 1);
    for (std::size_t k = 0; k < s.generator_size(); ++k)
      for (int i = 0; i < 3; ++i) {
        EXPECT_EQ(t.dense[t.waypoints[k] * 3 + i], s.g_state[k * 3 + i]);
        EXPECT_EQ(t.dense[t.waypoints[k + 1] * 3 + i], s.g_target[k * 3 + i]);
      }
  }
}

// The controller's pairs: at each generator waypoint the expert's control there and the time
// it holds it until its segment's stored node, so that holding it replays the expert there.
TEST(Pairs, ControllerPairsReplayTheExpertToItsNextNode) {
  const World w = car_world();
  ExpertPath p;
  p.world = 0;
  p.problem = 1000;
  Car::State x{0, 0, 0};
  p.states.assign(x.begin(), x.end());
  const Car::Control us[2] = {{1.0, 0.0}, {0.8, 0.5}};
  for (int k = 0; k < 2; ++k) {
    const double d = k == 0 ? 1.0 : 0.5;
    const int steps = static_cast<int>(std::lround(d / Car::kDt));
    ASSERT_EQ(propagate<Car>(x, us[k], steps, w), steps);
    p.states.insert(p.states.end(), x.begin(), x.end());
    p.controls.insert(p.controls.end(), us[k].begin(), us[k].end());
    p.durations.push_back(d);
    p.cost += d;
  }
  PairOptions o = exact_options();
  o.generator_interval = 0.4;  // waypoints 0, 0.4, 0.8, 1.2 (and the end 1.5)
  PairSet s;
  append_path_pairs("car", p, w, o, 1, s);
  ASSERT_EQ(s.control_dim, 2);
  ASSERT_EQ(s.controller_size(), 4u);
  ASSERT_EQ(s.c_target.size(), 4u * 3);
  const double hold[4] = {1.0, 0.6, 0.2, 0.3};
  for (std::size_t k = 0; k < 4; ++k) {
    const int seg = k < 3 ? 0 : 1;
    EXPECT_EQ(s.c_target[k * 3], us[seg][0]);
    EXPECT_EQ(s.c_target[k * 3 + 1], us[seg][1]);
    EXPECT_NEAR(s.c_target[k * 3 + 2], hold[k], 1e-9);
    EXPECT_EQ(s.c_world[k], 0);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(s.c_state[k * 3 + i], s.g_state[k * 3 + i]);
      EXPECT_EQ(s.c_goal[k * 3 + i], p.states[6 + i]);
    }
    Car::State y{s.c_state[k * 3], s.c_state[k * 3 + 1], s.c_state[k * 3 + 2]};
    const Car::Control u{s.c_target[k * 3], s.c_target[k * 3 + 1]};
    const int steps = static_cast<int>(std::lround(s.c_target[k * 3 + 2] / Car::kDt));
    ASSERT_EQ(propagate<Car>(y, u, steps, w), steps);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(y[i], p.states[(seg + 1) * 3 + i], 1e-9) << k;
  }
  // Hindsight: every pair's goal is where holding its control for its time leads (the expert's
  // own to its next node, and random ones).
  PairOptions h = o;
  h.controller_hindsight = true;
  h.controller_random_per_state = 3;
  PairSet hs;
  append_path_pairs("car", p, w, h, 1, hs);
  EXPECT_GT(hs.controller_size(), 4u);
  EXPECT_EQ(hs.g_target, s.g_target);  // G's pairs do not change
  for (std::size_t k = 0; k < hs.controller_size(); ++k) {
    Car::State y{hs.c_state[k * 3], hs.c_state[k * 3 + 1], hs.c_state[k * 3 + 2]};
    const Car::Control u{hs.c_target[k * 3], hs.c_target[k * 3 + 1]};
    const int steps = static_cast<int>(std::lround(hs.c_target[k * 3 + 2] / Car::kDt));
    ASSERT_GE(steps, 1);
    ASSERT_EQ(propagate<Car>(y, u, steps, w), steps);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(y[i], hs.c_goal[k * 3 + i], 1e-9) << k;
  }
  EXPECT_TRUE(
      PairOptions::from_json(Json{{"controller_hindsight", true}}, "t").controller_hindsight);
  EXPECT_THROW(PairOptions::from_json(Json{{"controller_hindsight", 1}}, "t"), Error);
  // Goal augmentation adds pairs with later waypoints as goals, the targets of their state.
  o.generator_goals_per_state = 2;
  PairSet aug;
  append_path_pairs("car", p, w, o, 1, aug);
  EXPECT_EQ(aug.controller_size(), aug.generator_size());
  EXPECT_GT(aug.controller_size(), 4u);
}

// G's goal augmentation: each state's pair again with later waypoints (not the path's end) as
// goals, the target unchanged; the D pairs do not move.
TEST(Pairs, GeneratorGoalAugmentation) {
  const World w = car_world();
  const ExpertPath p = straight_car_path(w);
  PairOptions o = exact_options();
  o.generator_interval = 0.4;  // waypoints 0, 0.4, 0.8, 1.2, 1.5: 4 pairs
  PairSet plain;
  append_path_pairs("car", p, w, o, 1, plain);
  ASSERT_EQ(plain.generator_size(), 4u);
  o.generator_goals_per_state = 2;
  PairSet aug;
  append_path_pairs("car", p, w, o, 1, aug);
  // Later waypoints other than the end: 3, 2, 1 and 0 for the four states, at most 2 each.
  ASSERT_EQ(aug.generator_size(), 4u + 2 + 2 + 1);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(aug.g_state[i * 3], plain.g_state[i * 3]);
    EXPECT_EQ(aug.g_goal[i * 3], plain.g_goal[i * 3]);
  }
  const double xs[5] = {0, 0.4, 0.8, 1.2, 1.5};
  for (std::size_t i = 4; i < aug.generator_size(); ++i) {
    const double x = aug.g_state[i * 3], g = aug.g_goal[i * 3], t = aug.g_target[i * 3];
    int k = -1;
    for (int j = 0; j < 4; ++j)
      if (std::abs(x - xs[j]) < 1e-9) k = j;
    ASSERT_GE(k, 0) << "state " << x;
    EXPECT_NEAR(t, xs[k + 1], 1e-9);  // the expert's next state
    EXPECT_GE(g, t - 1e-9);           // a waypoint after the state, up to the target itself
    EXPECT_LT(g, 1.5 - 1e-9);         // not the end: the plain pair has it
  }
  EXPECT_EQ(aug.d_state, plain.d_state);  // D pairs unchanged
  EXPECT_EQ(aug.d_goal, plain.d_goal);
  EXPECT_EQ(aug.d_label, plain.d_label);
  o.generator_goals_per_state = -1;
  EXPECT_THROW(resolve_pair_options("car", o), Error);
  EXPECT_EQ(
      PairOptions::from_json(Json{{"generator_goals_per_state", 3}}, "t").generator_goals_per_state,
      3);
}

TEST(Pairs, DiscriminatorLabelsWithGoalAugmentation) {
  const World w = car_world();
  const ExpertPath p = straight_car_path(w);
  PairSet s;
  append_path_pairs("car", p, w, exact_options(), 1, s);
  // D states every 0.2 s: t = 0, 0.2, …, 1.4 and the end 1.5 → 9 waypoints.
  // Path pairs: 8 states + the goal itself (label 0); augmented: Σ_{i=0..7} (7 − i) = 28.
  int path = 0, aug = 0;
  for (std::size_t i = 0; i < s.discriminator_size(); ++i) {
    const double x = s.d_state[i * 3], g = s.d_goal[i * 3], label = s.d_label[i];
    if (s.d_kind[i] == PairKind::kPath) {
      ++path;
      EXPECT_NEAR(g, 1.5, 1e-9);
      EXPECT_NEAR(label, 1.5 - x, 1e-9);  // v = 1: time-to-go = remaining distance
    } else {
      ASSERT_EQ(s.d_kind[i], PairKind::kAugmented);
      ++aug;
      EXPECT_GT(g, x);
      EXPECT_LT(g, 1.5 - 1e-9);
      EXPECT_NEAR(label, g - x, 1e-9);
      EXPECT_NEAR(std::fmod(g * 5 + 1e-6, 1.0), 0.0, 1e-4);  // a waypoint at a multiple of 0.2
    }
  }
  EXPECT_EQ(path, 9);
  EXPECT_EQ(aug, 28);
  // Capped augmentation: at most 3 per state, still distinct and correct.
  PairOptions o = exact_options();
  o.goals_per_state = 3;
  PairSet c;
  append_path_pairs("car", p, w, o, 7, c);
  int capped = 0;
  for (std::size_t i = 0; i < c.discriminator_size(); ++i)
    if (c.d_kind[i] == PairKind::kAugmented) {
      ++capped;
      EXPECT_NEAR(c.d_label[i], c.d_goal[i * 3] - c.d_state[i * 3], 1e-9);
    }
  EXPECT_EQ(capped, 3 + 3 + 3 + 3 + 3 + 2 + 1 + 0);
}

TEST(Pairs, PenaltySamples) {
  const World w = car_world();
  const ExpertPath p = straight_car_path(w);
  PairOptions o = exact_options();
  o.collision_samples_per_path = 3;
  o.unreachable_samples_per_path = 2;
  PairSet s;
  append_path_pairs("car", p, w, o, 5, s);
  int coll = 0, unr = 0;
  for (std::size_t i = 0; i < s.discriminator_size(); ++i) {
    Car::State x{s.d_state[i * 3], s.d_state[i * 3 + 1], s.d_state[i * 3 + 2]};
    Car::State g{s.d_goal[i * 3], s.d_goal[i * 3 + 1], s.d_goal[i * 3 + 2]};
    if (s.d_kind[i] == PairKind::kCollision) {
      ++coll;
      EXPECT_TRUE(Car::collides(x, w));
      EXPECT_DOUBLE_EQ(s.d_label[i], 50.0);
    } else if (s.d_kind[i] == PairKind::kUnreachable) {
      ++unr;
      EXPECT_TRUE(is_valid<Car>(x, w));
      EXPECT_GT(Car::distance(x, g), o.far_distance);
      EXPECT_DOUBLE_EQ(s.d_label[i], 50.0);
    }
  }
  EXPECT_EQ(coll, 3);
  EXPECT_EQ(unr, 2);
  // Deterministic given the seed.
  PairSet again;
  append_path_pairs("car", p, w, o, 5, again);
  EXPECT_EQ(again.d_state, s.d_state);
}

TEST(Pairs, QuadrotorCanonicalQuaternionSign) {
  const World w = make_world("quadrotor", 1.0, {{4.0, 4.0, 4.0}});
  ExpertPath p;
  Quadrotor::State x{0, 0, 0, 0, 0, 0, -1, 0, 0, 0, 0, 0, 0};  // q = −identity (same rotation)
  p.states.assign(x.begin(), x.end());
  const Quadrotor::Control u{-9.81, 0.0, 0.0, 0.0};  // hover
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ(propagate<Quadrotor>(x, u, 50, w), 50);
    p.states.insert(p.states.end(), x.begin(), x.end());
    p.controls.insert(p.controls.end(), u.begin(), u.end());
    p.durations.push_back(0.1);
  }
  PairOptions o = resolve_pair_options("quadrotor", {});
  o.penalty_time = 10;
  PairSet s;
  append_path_pairs("quadrotor", p, w, o, 3, s);
  ASSERT_EQ(s.generator_size(), 3u);  // raw nodes
  for (const auto* v : {&s.g_state, &s.g_goal, &s.g_target, &s.d_state, &s.d_goal})
    for (std::size_t i = 0; i < v->size() / 13; ++i) EXPECT_GE((*v)[i * 13 + 6], 0.0);
  EXPECT_NEAR(s.g_state[6], 1.0, 1e-12);
}

TEST(Pairs, SplitByPathIsDeterministic) {
  PairOptions o;
  int val = 0;
  for (int pid = 1000; pid < 11000; ++pid) {
    const bool v = is_validation_path(pid % 10, pid, o);
    EXPECT_EQ(v, is_validation_path(pid % 10, pid, o));
    val += v;
  }
  EXPECT_NEAR(val / 10000.0, 0.1, 0.02);
}

TEST(Pairs, LoadPackedDatasetAndSplit) {
  const test_support::TempDir scratch("mpcmpnet_pairs_dataset");
  const fs::path dir = scratch.path;
  fs::create_directories(dir / "worlds");
  const World w = car_world();
  save_world((dir / "worlds" / "world_00.json").string(), w);
  const VoxelSpec spec = voxel_spec_for("car");
  write_npy((dir / "worlds" / "world_00.voxels.npy").string(), {32, 32}, voxelize(w, spec));
  ExpertConfig cfg;
  cfg.system = "car";
  write_file_atomic((dir / "config.json").string(), cfg.to_json().dump());
  const ExpertPath base = straight_car_path(w);
  for (int k = 0; k < 40; ++k) {
    Json r;
    r["world"] = 0;
    r["problem"] = 1000 + k;
    r["role"] = k < 38 ? "train" : "test";
    r["solved"] = true;
    Json states = Json::array(), controls = Json::array();
    for (int i = 0; i < 3; ++i)
      states.push_back({base.states[i * 3], base.states[i * 3 + 1], base.states[i * 3 + 2]});
    for (int i = 0; i < 2; ++i)
      controls.push_back({base.controls[i * 2], base.controls[i * 2 + 1]});
    r["states"] = states;
    r["controls"] = controls;
    r["durations"] = base.durations;
    r["cost"] = base.cost;
    r["start"] = states[0];
    r["goal"] = states[2];
    char name[64];
    std::snprintf(name, sizeof name, "records/%s/w00/p%05d.json", k < 38 ? "train" : "test",
                  1000 + k);
    fs::create_directories((dir / name).parent_path());
    write_file_atomic((dir / name).string(), r.dump());
  }
  const std::vector<Json> before = load_records(dir.string());
  pack_dataset(dir.string());
  // The records are packed into one shard per role and world, in problem order, and read back
  // the same; the per-problem files and their folders are gone.
  EXPECT_TRUE(fs::is_regular_file(dir / "records" / "train" / "w00.jsonl"));
  EXPECT_TRUE(fs::is_regular_file(dir / "records" / "test" / "w00.jsonl"));
  EXPECT_FALSE(fs::exists(dir / "records" / "train" / "w00"));
  EXPECT_EQ(load_records(dir.string()), before);
  const std::vector<Json> test_world = load_world_records(dir.string(), "test", 0);
  ASSERT_EQ(test_world.size(), 2u);
  EXPECT_EQ(test_world[0]["problem"], 1038);
  // A per-problem file beside its shard: the same record is read once, a different one is an
  // error naming both.
  const fs::path again = dir / "records" / "test" / "w00" / "p01039.json";
  fs::create_directories(again.parent_path());
  write_file_atomic(again.string(), test_world[1].dump());
  EXPECT_EQ(load_records(dir.string()).size(), 40u);
  EXPECT_EQ(load_world_records(dir.string(), "test", 0).size(), 2u);
  Json changed = test_world[1];
  changed["cost"] = 9.0;
  write_file_atomic(again.string(), changed.dump());
  for (const auto& read :
       {std::function<void()>([&] { load_records(dir.string()); }),
        std::function<void()>([&] { load_world_records(dir.string(), "test", 0); })}) {
    try {
      read();
      FAIL() << "no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("p01039.json"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("w00.jsonl"), std::string::npos) << e.what();
    }
  }
  fs::remove_all(again.parent_path());
  const ExpertDataset d = load_expert_dataset(dir.string());
  EXPECT_EQ(d.system, "car");
  ASSERT_EQ(d.paths.size(), 40u);
  EXPECT_EQ(d.voxels.at(0).size(), 1024u);
  EXPECT_NE(d.hash, 0u);
  PairOptions o;
  o.val_fraction = 0.25;
  const TrainingPairs t = make_training_pairs(d, o);
  EXPECT_EQ(t.train_paths + t.val_paths, 38);  // test paths are never used
  EXPECT_GT(t.val_paths, 0);
  EXPECT_EQ(t.train.generator_size(), 2u * t.train_paths);
  EXPECT_DOUBLE_EQ(t.options.penalty_time, 3.0);  // 2 × the largest training cost
  // Corrupt arrays are reported with the file name.
  write_file_atomic((dir / "arrays" / "states.npy").string(), "garbage");
  try {
    load_expert_dataset(dir.string());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("states.npy"), std::string::npos) << e.what();
  }
}
