// World generation rules, JSON round trips and voxel fractions.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <map>

#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/npy.hpp"
#include "mpcmpnet/data/expert.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "mpcmpnet/world/generate.hpp"
#include "mpcmpnet/world/voxel.hpp"

#include "planning_fixture.hpp"

using namespace mpcmpnet;

namespace {
double min_pair_distance(const World& w) {
  double m = 1e9;
  for (std::size_t i = 0; i < w.centers.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) {
      const auto& a = w.centers[i];
      const auto& b = w.centers[j];
      m = std::min(m, std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]));
    }
  return m;
}
}  // namespace

TEST(Worlds, GenerationIsDeterministicAndFollowsTheRules) {
  for (const char* sys : kSystemNames) {
    const auto a = generate_standard_worlds(sys), b = generate_standard_worlds(sys);
    ASSERT_EQ(a.size(), 12u);
    for (int i = 0; i < 12; ++i) {
      EXPECT_EQ(a[i].centers, b[i].centers) << sys << " " << i;
      EXPECT_EQ(a[i].id, i);
      EXPECT_EQ(a[i].split, i < 10 ? "seen" : "unseen");
    }
    EXPECT_NE(a[0].centers, a[1].centers) << sys;
  }
  for (const World& w : generate_standard_worlds("acrobot")) {
    ASSERT_EQ(w.centers.size(), 4u);
    EXPECT_EQ(w.obstacle_width, 6.0);
    EXPECT_GE(min_pair_distance(w), 24.0);
    const double sx[4] = {1, -1, 1, -1}, sy[4] = {1, 1, -1, -1};
    for (int q = 0; q < 4; ++q) {
      const auto& c = w.centers[q];
      const double r = std::hypot(c[0], c[1]);
      EXPECT_GE(r, 24.0 - 1e-9);
      EXPECT_LE(r, 30.0 + 1e-9);
      EXPECT_GE(c[0] * sx[q], 0.0);
      EXPECT_GE(c[1] * sy[q], 0.0);
    }
    EXPECT_LE(w.centers[1][0], -3.6);
    EXPECT_GE(w.centers[2][0], 3.6);
    EXPECT_FALSE(Acrobot::collides({0, 0, 0, 0}, w));
  }
  for (const World& w : generate_standard_worlds("cartpole")) {
    ASSERT_EQ(w.centers.size(), 7u);
    EXPECT_GE(min_pair_distance(w), 4.8);
    for (const auto& c : w.centers) {
      EXPECT_TRUE(c[1] == -2.75 || c[1] == 3.75);
      EXPECT_LE(std::fabs(c[0]), 17.0);
    }
  }
  for (const World& w : generate_standard_worlds("car")) {
    ASSERT_EQ(w.centers.size(), 5u);
    EXPECT_GE(min_pair_distance(w), 16.0);
    for (const auto& c : w.centers) {
      EXPECT_LE(std::fabs(c[0]), 21.0);
      EXPECT_LE(std::fabs(c[1]), 31.0);
    }
  }
  const auto quad = generate_standard_worlds("quadrotor");
  EXPECT_EQ(quad[0].centers.size(), 10u);
  EXPECT_NEAR(quad[0].centers[0][0], -1.699173927307129, 1e-12);
  EXPECT_EQ(quad[0].dim, 3);
}

// The world families (held-out 100–119, validation 200–219, training 1000–1199): split = the
// family's name, the
// same rules as the standard worlds (counts, widths, spacing) from seeds of their own, and no
// world equal to a standard one or to another family's.
TEST(WorldFamilies, DrawnByTheRulesFromTheirOwnSeedAndNotStandard) {
  EXPECT_EQ(world_family("heldout").seed, kHeldoutWorldSeed);
  EXPECT_THROW(world_family("standard"), Error);
  const std::map<std::string, double> spacing = {
      {"acrobot", 24.0}, {"cartpole", 4.8}, {"car", 16.0}, {"quadrotor", 1.5}, {"dyncar", 16.0}};
  for (const char* sys : kSystemNames) {
    const auto standard = generate_standard_worlds(sys);
    std::vector<World> seen_in_families;
    for (const WorldFamily& f : kWorldFamilies) {
      SCOPED_TRACE(f.name);
      EXPECT_NE(f.seed, kDefaultWorldSeed);
      const auto h = generate_family_worlds(sys, f), again = generate_family_worlds(sys, f);
      ASSERT_EQ(h.size(), static_cast<std::size_t>(f.count));
      for (int i = 0; i < f.count; ++i) {
        const World& w = h[i];
        EXPECT_EQ(w.id, f.first_id + i);
        EXPECT_EQ(world_family_of_id(w.id), &f);
        EXPECT_EQ(w.split, f.name);
        EXPECT_EQ(w.seed, f.seed);
        EXPECT_EQ(w.centers, again[i].centers) << sys << " " << w.id;
        EXPECT_EQ(w.centers.size(), standard[0].centers.size()) << sys;
        EXPECT_EQ(w.obstacle_width, standard[0].obstacle_width) << sys;
        EXPECT_GE(min_pair_distance(w), spacing.at(sys)) << sys << " " << w.id;
        for (const World& s : standard) EXPECT_NE(w.centers, s.centers) << sys << " " << w.id;
        for (const World& o : seen_in_families) EXPECT_NE(w.centers, o.centers) << sys;
        if (std::string(sys) == "quadrotor")
          for (const auto& c : w.centers)
            for (double v : c) EXPECT_LE(std::fabs(v), 5.0);
      }
      seen_in_families.insert(seen_in_families.end(), h.begin(), h.end());
    }
    for (const World& s : standard) EXPECT_EQ(world_family_of_id(s.id), nullptr);
  }
  EXPECT_EQ(generate_heldout_worlds("car")[3].centers,
            generate_world("car", 103, kHeldoutWorldSeed).centers);
  EXPECT_THROW(generate_world("car", 12), Error);
  EXPECT_THROW(generate_world("car", 120), Error);
  EXPECT_THROW(generate_world("car", 220), Error);
  EXPECT_THROW(generate_world("car", 1200), Error);
}

// The shipped families (data/heldout, data/validation, data/training) are the generated ones,
// their problems are problems of their own worlds (test problems only for the families nothing
// trains on), and no standard dataset holds a family's world.
TEST(WorldFamilies, ShippedFamiliesShareNothingWithTheStandardDatasets) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(MPCMPNET_SOURCE_DIR) / "data";
  int checked = 0;
  for (const WorldFamily& f : kWorldFamilies) {
    if (!fs::exists(root / f.name)) continue;
    for (const char* sys : kSystemNames) {
      const fs::path worlds = root / f.name / "worlds" / sys;
      if (!fs::exists(worlds)) continue;
      for (const World& g : generate_family_worlds(sys, f)) {
        const World w = load_world(world_base(worlds.string(), g.id) + ".json");
        EXPECT_EQ(w.centers, g.centers) << sys << " " << g.id;
        EXPECT_EQ(w.split, f.name);
      }
      ++checked;
      const fs::path data = root / f.name / sys;
      if (fs::exists(data / "records")) {
        for (const Json& r : load_records(data.string())) {
          EXPECT_EQ(world_family_of_id(r.at("world").get<int>()), &f) << sys;
          if (!f.trained_on) EXPECT_EQ(r.at("role").get<std::string>(), "test") << sys;
        }
      }
    }
  }
  if (checked == 0) GTEST_SKIP() << "no world family shipped in this checkout";
  for (const char* sys : kSystemNames) {
    const fs::path standard = root / sys;
    if (!fs::exists(standard)) continue;
    for (const auto& e : fs::directory_iterator(standard / "worlds")) {
      if (e.path().extension() != ".json") continue;
      EXPECT_EQ(world_family_of_id(load_world(e.path().string()).id), nullptr) << e.path();
    }
    const NpyArray ids = read_npy((standard / "arrays" / "path_world.npy").string());
    for (const std::int64_t id : ids.as_int64())
      EXPECT_EQ(world_family_of_id(static_cast<int>(id)), nullptr) << sys;
  }
}

TEST(Worlds, SeedChangesTheWorld) {
  EXPECT_NE(generate_world("car", 0, 1).centers, generate_world("car", 0, 2).centers);
}

TEST(Worlds, JsonRoundTripAndExtraKeys) {
  const World w = generate_world("cartpole", 3);
  const std::string path = test_temp_path("w.json");
  save_world(path, w);
  const World r = load_world(path);
  EXPECT_EQ(r.centers, w.centers);
  EXPECT_EQ(r.system, "cartpole");
  EXPECT_EQ(r.id, 3);
  EXPECT_EQ(r.seed, w.seed);
  Json j = world_to_json(w);
  j["something_new"] = {1, 2, 3};
  j["author"] = "someone";
  EXPECT_EQ(world_from_json(j, "x").centers, w.centers);
}

TEST(Worlds, BadInputIsAClearError) {
  auto expect_error = [](const Json& j, const std::string& needle) {
    try {
      world_from_json(j, "bad.json");
      FAIL() << "accepted " << j.dump();
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("bad.json"), std::string::npos) << m;
      EXPECT_NE(m.find(needle), std::string::npos) << m;
    }
  };
  expect_error(Json::parse(R"({"obstacle_width":1,"obstacles":[]})"), "system");
  expect_error(Json::parse(R"({"system":"boat","obstacle_width":1,"obstacles":[]})"),
               "unknown system");
  expect_error(Json::parse(R"({"system":"car","obstacle_width":-1,"obstacles":[]})"),
               "\"obstacle_width\": must be in [1e-09, 1e+06] (got -1)");
  expect_error(Json::parse(R"({"system":"car","obstacle_width":8,"obstacles":[[1e308,0]]})"),
               "obstacle 0: must be in [-1e+06, 1e+06] (got 1e+308)");
  expect_error(Json::parse(R"({"system":"car","obstacle_width":8,"obstacles":[],"id":2.5})"),
               "\"id\": must be a whole number in [0, 1000000] (got 2.5)");
  expect_error(Json::parse(R"({"system":"car","obstacle_width":8,"obstacles":[[1,2,3]]})"),
               "expected 2");
  expect_error(Json::parse(R"({"system":"quadrotor","obstacle_width":1,"obstacles":[[1,2]]})"),
               "expected 3");
  expect_error(Json::parse(R"({"system":"car","obstacle_width":8,"obstacles":[[1,null]]})"),
               "finite");
  expect_error(Json::parse(R"({"system":"car","obstacle_width":8,"obstacles":{}})"), "list");
  expect_error(Json::parse(R"([1,2])"), "object");
  try {
    load_world(test_temp_path("does_not_exist.json"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
  const std::string broken = test_temp_path("broken.json");
  write_file_atomic(broken, "{\"system\": \"car\", ");
  try {
    load_world(broken);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("malformed JSON"), std::string::npos);
  }
}

TEST(Voxels, HandComputedCells) {
  // Acrobot grid: 32 cells of 2.5 over [−40, 40]. A square of side 6 centred at (1.25, 1.25)
  // spans [−1.75, 4.25]: cell 15 ([−2.5, 0]) is 0.7 covered per axis, 16 fully, 17 0.7.
  const World w = make_world("acrobot", 6, {{1.25, 1.25, 0}});
  const VoxelSpec spec = voxel_spec_for("acrobot");
  const auto g = voxelize(w, spec);
  ASSERT_EQ(g.size(), 32u * 32u);
  auto at = [&](int ix, int iy) { return g[ix * 32 + iy]; };
  EXPECT_NEAR(at(15, 15), 0.49, 1e-6);
  EXPECT_NEAR(at(16, 16), 1.0, 1e-6);
  EXPECT_NEAR(at(17, 16), 0.7, 1e-6);
  EXPECT_NEAR(at(16, 17), 0.7, 1e-6);
  EXPECT_NEAR(at(15, 17), 0.49, 1e-6);
  EXPECT_NEAR(at(14, 16), 0.0, 1e-6);
  double area = 0;
  for (float v : g) area += v * 2.5 * 2.5;
  EXPECT_NEAR(area, 36.0, 1e-4);
  // x is the first index: an off-centre obstacle in x only moves the first index.
  const auto g2 = voxelize(make_world("acrobot", 2.5, {{-38.75, 1.25, 0}}), spec);
  EXPECT_NEAR(g2[0 * 32 + 16], 1.0, 1e-6);
}

TEST(Voxels, CartPoleAnisotropicCells) {
  // Cart-pole cells: 65/32 = 2.03125 wide, 12/32 = 0.375 high.
  const World w = make_world("cartpole", 4, {{0, 3.75, 0}});
  const auto g = voxelize(w, voxel_spec_for("cartpole"));
  double area = 0;
  for (float v : g) area += v * (65.0 / 32) * (12.0 / 32);
  // The obstacle spans y ∈ [1.75, 5.75], inside [−6, 6]: full area 16.
  EXPECT_NEAR(area, 16.0, 1e-4);
  // Cell ix = 16 spans x ∈ [0, 2.03125], covered on [0, 2]. Cell iy = 21 spans y ∈ [1.875, 2.25]
  // (fully covered); iy = 20 spans [1.5, 1.875], covered on [1.75, 1.875] = 1/3.
  const double fx = 2.0 / 2.03125;
  EXPECT_NEAR(g[16 * 32 + 21], fx, 1e-6);
  EXPECT_NEAR(g[16 * 32 + 20], fx / 3.0, 1e-6);
}

TEST(Voxels, OverlappingCubesCountOnce) {
  // Quadrotor grid: cells of 10/32 = 0.3125. Two unit cubes overlapping in [0, 0.5] along x.
  const World w = make_world("quadrotor", 1, {{0, 0, 0}, {0.5, 0, 0}});
  const auto g = voxelize(w, voxel_spec_for("quadrotor"));
  ASSERT_EQ(g.size(), 32u * 32u * 32u);
  double vol = 0;
  for (float v : g) {
    EXPECT_LE(v, 1.0f);
    vol += v * std::pow(0.3125, 3);
  }
  EXPECT_NEAR(vol, 1.5, 1e-4);
}

TEST(Voxels, ObstacleOutsideTheWorkspaceIsClipped) {
  const auto g = voxelize(make_world("car", 8, {{25, 35, 0}}), voxel_spec_for("car"));
  double area = 0;
  for (float v : g) area += v * (50.0 / 32) * (70.0 / 32);
  EXPECT_NEAR(area, 16.0, 1e-4);  // one quarter inside
}

TEST(Npy, RoundTrip) {
  const std::string path = test_temp_path("a.npy");
  std::vector<float> data = {1, 2, 3, 4, 5, 6};
  write_npy(path, {2, 3}, data);
  const NpyArray a = read_npy(path);
  EXPECT_EQ(a.dtype, "<f4");
  EXPECT_EQ(a.shape, (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(a.as_float(), data);
  // Header is padded to a multiple of 64 bytes, as numpy writes it.
  const std::string raw = read_text_file(path);
  EXPECT_EQ((raw.size() - 24) % 64, 0u);
  write_file_atomic(path, raw.substr(0, raw.size() - 4));
  try {
    read_npy(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos);
  }
}
