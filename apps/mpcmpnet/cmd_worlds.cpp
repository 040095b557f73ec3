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
      "Write the 12 standard worlds of a system (ids 0-9 seen, 10-11 unseen), or the 20 worlds "
      "of a family (--family heldout: ids 100-119, validation: 200-219; training: the 200 "
      "worlds 1000-1199), and their voxel grids");
  static std::string system, out, family = "standard";
  static std::uint64_t seed = 0;
  gen->add_option("--system", system, "one of: " + system_names_text())->required();
  gen->add_option("--out", out, "output folder")->required();
  gen->add_option("--family", family,
                  "standard (ids 0-11) | training (ids 1000-1199, more worlds to train on) | "
                  "validation (ids 200-219, for model selection and tuning) | heldout (ids "
                  "100-119, for final reporting only)")
      ->capture_default_str();
  add_number(gen, "--seed", seed,
             "generator seed (default: " + std::to_string(kDefaultWorldSeed) +
                 " standard, the family's own otherwise: docs/DATA.md)",
             0, 9.2e18);
  gen->callback([] {
    if (family != "standard" && !find_world_family(family))
      fail("--family",
           "must be one of standard, " + world_family_names() + " (got '" + family + "')");
    const auto worlds = family == "standard"
                            ? generate_standard_worlds(system, seed != 0 ? seed : kDefaultWorldSeed)
                            : generate_family_worlds(system, world_family(family), seed);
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
