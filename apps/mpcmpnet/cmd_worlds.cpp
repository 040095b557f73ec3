// mpcmpnet worlds generate | voxelize
#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/npy.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "mpcmpnet/world/generate.hpp"
#include "mpcmpnet/world/voxel.hpp"

namespace mpcmpnet::cli {

namespace {

void register_worlds(CLI::App& app) {
  auto* worlds = app.add_subcommand("worlds", "Generate and voxelise obstacle worlds");
  worlds->require_subcommand(1);

  auto* gen = worlds->add_subcommand(
      "generate",
      "Write the 12 standard worlds of a system (ids 0-9 seen, 10-11 unseen), or its 20 "
      "held-out worlds (ids 100-119, --family heldout), and their voxel grids");
  static std::string system, out, family = "standard";
  static std::uint64_t seed = 0;
  gen->add_option("--system", system, "acrobot | cartpole | car | quadrotor")->required();
  gen->add_option("--out", out, "output folder")->required();
  gen->add_option("--family", family,
                  "standard (ids 0-11) | heldout (ids 100-119, for final reporting only)")
      ->capture_default_str();
  add_number(gen, "--seed", seed,
             "generator seed (default: " + std::to_string(kDefaultWorldSeed) + " standard, " +
                 std::to_string(kHeldoutWorldSeed) + " heldout)",
             0, 9.2e18);
  gen->callback([] {
    if (family != "standard" && family != "heldout")
      fail("--family", "must be standard or heldout (got '" + family + "')");
    const bool heldout = family == "heldout";
    const std::uint64_t s = seed != 0 ? seed : heldout ? kHeldoutWorldSeed : kDefaultWorldSeed;
    const auto worlds =
        heldout ? generate_heldout_worlds(system, s) : generate_standard_worlds(system, s);
    const VoxelSpec spec = voxel_spec_for(system);
    for (const World& w : worlds) {
      const std::string base = world_base(out, w.id);
      save_world(base + ".json", w);
      write_npy(base + ".voxels.npy", voxel_shape(spec), voxelize(w, spec));
    }
    std::printf("wrote %zu %s worlds (+ voxel grids) to %s\n", worlds.size(), system.c_str(),
                out.c_str());
  });

  auto* vox =
      worlds->add_subcommand("voxelize", "Rasterise one world file into a .npy coverage grid");
  static std::string world_path, npy_out;
  vox->add_option("--world", world_path, "world JSON")->required();
  vox->add_option("--out", npy_out, "output .npy")->required();
  vox->callback([] {
    const World w = load_world(world_path);
    const VoxelSpec spec = voxel_spec_for(w.system);
    write_npy(npy_out, voxel_shape(spec), voxelize(w, spec));
    std::printf("wrote %s\n", npy_out.c_str());
  });
}

const Registrar registrar(20, register_worlds);

}  // namespace

}  // namespace mpcmpnet::cli
