#include "mpcmpnet/world/world.hpp"

#include <cstdio>
#include <filesystem>

#include "mpcmpnet/core/checked.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/systems/registry.hpp"

namespace mpcmpnet {

void World::update_boxes() {
  boxes.clear();
  const double h = obstacle_width / 2;
  for (const auto& c : centers) {
    Box b;
    for (int i = 0; i < 3; ++i) {
      const bool used = i < dim;
      b.lo[i] = used ? c[i] - h : 0.0;
      b.hi[i] = used ? c[i] + h : 0.0;
    }
    boxes.push_back(b);
  }
}

World make_world(const std::string& system, double obstacle_width,
                 const std::vector<std::array<double, 3>>& centers) {
  World w;
  w.system = system;
  w.dim = visit_system(system, [](auto s) { return decltype(s)::kWorkspaceDim; });
  w.obstacle_width = obstacle_width;
  w.centers = centers;
  w.update_boxes();
  return w;
}

Json world_to_json(const World& w) {
  Json j;
  j["system"] = w.system;
  if (w.id >= 0) j["id"] = w.id;
  if (!w.split.empty()) j["split"] = w.split;
  if (!w.generator.empty()) j["generator"] = w.generator;
  if (w.seed != 0) j["seed"] = w.seed;
  j["obstacle_width"] = w.obstacle_width;
  Json obs = Json::array();
  for (const auto& c : w.centers) {
    Json p = Json::array();
    for (int i = 0; i < w.dim; ++i) p.push_back(c[i]);
    obs.push_back(p);
  }
  j["obstacles"] = obs;
  return j;
}

World world_from_json(const Json& j, const std::string& where) {
  if (!j.is_object()) fail(where, "world must be a JSON object");
  const Json& sys = require_key(j, "system", where);
  if (!sys.is_string()) fail(where, "\"system\" must be a string");
  const std::string system = sys.get<std::string>();
  if (!is_known_system(system))
    fail(where, "unknown system '" + system + "' (expected one of: " + system_names_text() + ")");
  // Worlds span tens of units; far larger numbers are a corrupt file, not a world.
  constexpr double kMaxCoordinate = 1e6;
  const double width = json_field<double>(require_key(j, "obstacle_width", where),
                                          where + ": \"obstacle_width\"", 1e-9, kMaxCoordinate);
  const Json& obs = require_key(j, "obstacles", where);
  if (!obs.is_array()) fail(where, "\"obstacles\" must be a list of centres");
  World w;
  w.system = system;
  w.dim = visit_system(system, [](auto s) { return decltype(s)::kWorkspaceDim; });
  w.obstacle_width = width;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const auto v = require_number_array(obs[i], "obstacle " + std::to_string(i), where,
                                        static_cast<std::size_t>(w.dim));
    std::array<double, 3> c{0, 0, 0};
    for (int k = 0; k < w.dim; ++k)
      c[k] = check_real(v[k], where + ": obstacle " + std::to_string(i), -kMaxCoordinate,
                        kMaxCoordinate);
    w.centers.push_back(c);
  }
  if (auto it = j.find("id"); it != j.end())
    w.id = json_field<int>(*it, where + ": \"id\"", 0, 1e6);
  if (auto it = j.find("split"); it != j.end() && it->is_string()) w.split = it->get<std::string>();
  if (auto it = j.find("generator"); it != j.end() && it->is_string())
    w.generator = it->get<std::string>();
  if (auto it = j.find("seed"); it != j.end() && it->is_number_unsigned())
    w.seed = it->get<std::uint64_t>();
  w.source_path = where;
  w.update_boxes();
  return w;
}

std::string world_base(const std::string& dir, int id) {
  char stem[32];
  std::snprintf(stem, sizeof stem, "world_%02d", id);
  return (std::filesystem::path(dir) / stem).string();
}

World load_world(const std::string& path) {
  return world_from_json(read_json_file(path), path);
}

void save_world(const std::string& path, const World& w) {
  write_file_atomic(path, world_to_json(w).dump(1) + "\n");
}

}  // namespace mpcmpnet
