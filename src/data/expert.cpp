#include "mpcmpnet/data/expert.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <tuple>

#include "mpcmpnet/core/checked.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/npy.hpp"
#include "mpcmpnet/core/progress.hpp"
#include "mpcmpnet/problems/problems.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "mpcmpnet/world/generate.hpp"

namespace mpcmpnet {

namespace fs = std::filesystem;

Json ExpertConfig::to_json() const {
  Json j;
  j["system"] = system;
  j["planner"] = "sst";
  j["iterations"] = iterations;
  j["seed"] = seed;
  j["problem_seed"] = problem_seed;
  j["min_steps"] = sst.min_steps;
  j["max_steps"] = sst.max_steps;
  j["delta_near"] = sst.delta_near;
  j["delta_drain"] = sst.delta_drain;
  j["goal_bias"] = sst.goal_bias;
  return j;
}

ExpertConfig ExpertConfig::from_json(const Json& j, const std::string& where) {
  ExpertConfig c;
  try {
    c.system = j.at("system").get<std::string>();
    c.iterations = j.at("iterations").get<std::int64_t>();
    c.seed = j.at("seed").get<std::uint64_t>();
    c.problem_seed = j.at("problem_seed").get<std::uint64_t>();
    c.sst.min_steps = j.at("min_steps").get<int>();
    c.sst.max_steps = j.at("max_steps").get<int>();
    c.sst.delta_near = j.at("delta_near").get<double>();
    c.sst.delta_drain = j.at("delta_drain").get<double>();
    c.sst.goal_bias = j.at("goal_bias").get<double>();
  } catch (const std::exception& e) {
    fail(where, std::string("bad expert configuration: ") + e.what());
  }
  return c;
}

std::int64_t default_expert_iterations(const std::string& system) {
  return visit_system(system, [](auto s) { return decltype(s)::kExpertIterations; });
}

namespace {

std::string resolved_role(const GenerateOptions& o) {
  if (!o.role.empty()) return o.role;
  return o.split == "seen" ? "train" : "test";
}

template <System S>
Json run_expert(const World& w, const Problem& p, const ExpertTask& t, const ExpertConfig& c) {
  typename S::State start, goal;
  for (int i = 0; i < S::kStateDim; ++i) {
    start[i] = p.start[i];
    goal[i] = p.goal[i];
  }
  Termination term;
  term.time_limit_s = 1e9;  // the budget is in iterations, so the result is reproducible
  term.max_iterations = c.iterations;
  term.stop_at_first_solution = false;
  const std::uint64_t seed = derive_seed(
      c.seed, {static_cast<std::uint64_t>(t.world_id), static_cast<std::uint64_t>(t.problem_id)});
  const PlanResult r = solve_sst<S>(w, start, goal, term, seed, c.sst);
  Json j;
  j["format"] = "mpcmpnet-expert-record-v1";
  j["system"] = S::kName;
  j["world"] = t.world_id;
  j["problem"] = t.problem_id;
  j["role"] = t.role;
  j["solved"] = r.solved;
  j["start"] = p.start;
  j["goal"] = p.goal;
  Json states = Json::array(), controls = Json::array(), durations = Json::array();
  states.push_back(p.start);
  for (const PlanSegment& s : r.segments) {
    states.push_back(s.state);
    controls.push_back(s.control);
    durations.push_back(s.duration);
  }
  j["states"] = states;
  j["controls"] = controls;
  j["durations"] = durations;
  j["cost"] = r.solved ? r.cost : 0.0;
  j["first_solution_iteration"] = r.cost_history.empty() ? -1 : r.cost_history.front().iteration;
  j["first_solution_cost"] = r.cost_history.empty() ? 0.0 : r.cost_history.front().cost;
  j["iterations"] = r.iterations;
  j["tree_size"] = r.tree_size;
  j["time_s"] = r.time_s;
  j["config"] = c.to_json();
  return j;
}

}  // namespace

std::string record_path(const std::string& dir, const ExpertTask& t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "w%02d/p%05d.json", t.world_id, t.problem_id);
  return (fs::path(dir) / "records" / t.role / buf).string();
}

std::string record_shard_path(const std::string& dir, const std::string& role, int world) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "w%02d.jsonl", world);
  return (fs::path(dir) / "records" / role / buf).string();
}

namespace {

// A record read from the store, and where it came from (a file, or a shard's file:line).
struct StoredRecord {
  Json record;
  std::string where;
};
using RecordKey = std::tuple<std::string, int, int>;  // role, world, problem
using RecordStore = std::map<RecordKey, StoredRecord>;

RecordKey record_key(const Json& j, const std::string& where) {
  const Json& role = require_key(j, "role", where);
  if (!role.is_string()) fail(where, "\"role\" must be a string");
  return {role.get<std::string>(),
          static_cast<int>(
              json_integer(require_key(j, "world", where), where + ": \"world\"", 0, 1000000)),
          static_cast<int>(json_integer(require_key(j, "problem", where), where + ": \"problem\"",
                                        0, 2147483647))};
}

// The records of one packed shard, one JSON object per line.
std::vector<StoredRecord> read_shard(const std::string& path) {
  std::vector<StoredRecord> out;
  const std::string text = read_text_file(path);
  std::size_t begin = 0;
  for (int line = 1; begin < text.size(); ++line) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    const std::string where = path + ":" + std::to_string(line);
    if (end > begin) {
      try {
        out.push_back({Json::parse(text.begin() + static_cast<std::ptrdiff_t>(begin),
                                   text.begin() + static_cast<std::ptrdiff_t>(end)),
                       where});
      } catch (const Json::parse_error& e) {
        fail(where, std::string("not a JSON record: ") + e.what());
      }
    }
    begin = end + 1;
  }
  return out;
}

// Adds a record; the same problem twice must be the same record.
void add_record(RecordStore& store, StoredRecord r) {
  const RecordKey key = record_key(r.record, r.where);
  auto [it, inserted] = store.try_emplace(key, std::move(r));
  if (!inserted && it->second.record != r.record)
    fail(r.where,
         "differs from " + it->second.where + " (the same problem with a different result)");
}

// Every record under root: per-problem files (*.json) and packed shards (*.jsonl) at any depth,
// checked against the state and control sizes. `files` (if given) collects the per-problem
// files read.
RecordStore read_store(const fs::path& root, std::size_t nx, std::size_t nu,
                       std::vector<fs::path>* files = nullptr) {
  std::vector<fs::path> paths;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file() &&
        (e.path().extension() == ".json" || e.path().extension() == ".jsonl"))
      paths.push_back(e.path());
  std::sort(paths.begin(), paths.end());
  RecordStore store;
  for (const auto& path : paths) {
    if (path.extension() == ".jsonl") {
      for (StoredRecord& r : read_shard(path.string())) {
        check_record(r.record, nx, nu, r.where);
        add_record(store, std::move(r));
      }
    } else {
      StoredRecord r{read_json_file(path.string()), path.string()};
      check_record(r.record, nx, nu, r.where);
      add_record(store, std::move(r));
      if (files) files->push_back(path);
    }
  }
  return store;
}

std::pair<std::size_t, std::size_t> dataset_dims(const std::string& dir) {
  const std::string config_path = (fs::path(dir) / "config.json").string();
  const Json config = read_json_file(config_path);
  const Json& system = require_key(config, "system", config_path);
  if (!system.is_string() || !is_known_system(system.get<std::string>()))
    fail(config_path, "\"system\" is not a known system (got " + system.dump() + ")");
  return visit_system(system.get<std::string>(), [](auto s) {
    return std::pair<std::size_t, std::size_t>(decltype(s)::kStateDim, decltype(s)::kControlDim);
  });
}

// Writes the store as one shard per (role, world) under dir/records, each atomically, then
// removes the per-problem files that were read into it (and folders left empty).
void write_shards(const std::string& dir, const RecordStore& store,
                  const std::vector<fs::path>& files_read) {
  std::map<std::pair<std::string, int>, std::string> shards;
  for (const auto& [key, r] : store) {
    std::string& text = shards[{std::get<0>(key), std::get<1>(key)}];
    text += r.record.dump();
    text += '\n';
  }
  for (const auto& [group, text] : shards) {
    const std::string path = record_shard_path(dir, group.first, group.second);
    fs::create_directories(fs::path(path).parent_path());
    std::error_code ec;
    if (fs::exists(path, ec) && read_text_file(path) == text) continue;
    write_file_atomic(path, text);
  }
  for (const auto& f : files_read) {
    std::error_code ec;
    fs::remove(f, ec);
    if (fs::is_empty(f.parent_path(), ec)) fs::remove(f.parent_path(), ec);
  }
}

}  // namespace

namespace {

// Reads every record once, moves the per-problem files into their shards, and returns the store.
RecordStore pack_store(const std::string& dir) {
  const fs::path root = fs::path(dir) / "records";
  if (!fs::exists(root)) fail(dir, "no records/ folder: not a dataset");
  const auto [nx, nu] = dataset_dims(dir);
  std::vector<fs::path> files;
  RecordStore store = read_store(root, nx, nu, &files);
  if (!files.empty()) write_shards(dir, store, files);
  return store;
}

}  // namespace

void pack_record_shards(const std::string& dir) {
  pack_store(dir);
}

std::vector<Json> load_world_records(const std::string& dir, const std::string& role, int world) {
  RecordStore store;  // one role and world: in problem order
  std::error_code ec;
  const std::string shard = record_shard_path(dir, role, world);
  if (fs::is_regular_file(shard, ec))
    for (StoredRecord& r : read_shard(shard)) add_record(store, std::move(r));
  char wdir[16];
  std::snprintf(wdir, sizeof wdir, "w%02d", world);
  const fs::path folder = fs::path(dir) / "records" / role / wdir;
  if (fs::is_directory(folder, ec)) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(folder))
      if (e.path().extension() == ".json") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) add_record(store, {read_json_file(f.string()), f.string()});
  }
  std::vector<Json> out;
  for (auto& [key, r] : store) out.push_back(std::move(r.record));
  return out;
}

std::vector<ExpertTask> expert_tasks(const GenerateOptions& o) {
  const WorldFamily* family = find_world_family(o.split);
  if (!family && o.split != "seen" && o.split != "unseen")
    fail("--split",
         "must be one of seen, unseen, " + world_family_names() + " (got '" + o.split + "')");
  const std::string role = resolved_role(o);
  if (role != "train" && role != "test") fail("--role", "must be train or test");
  // The measuring families' problems are references, never training data.
  if (family && !family->trained_on && role != "test")
    fail("--role", std::string(family->name) + " worlds are never trained on: their role is test");
  if (o.problems_per_world <= 0) fail("--problems-per-world", "must be positive");
  if (o.shard_count < 1 || o.shard_index < 0 || o.shard_index >= o.shard_count)
    fail("--shard", "must be k/K with 0 <= k < K");
  const int first =
      o.first_problem >= 0 ? o.first_problem : (role == "test" ? 0 : kFirstTrainingProblemId);
  if (role == "test" && first + o.problems_per_world > kFirstTrainingProblemId)
    fail("--problems-per-world",
         "test problem ids must stay below " + std::to_string(kFirstTrainingProblemId));
  if (role == "train" && first < kFirstTrainingProblemId)
    fail("--first-problem",
         "training problem ids start at " + std::to_string(kFirstTrainingProblemId));
  const int w0 = family ? family->first_id : o.split == "seen" ? 0 : kSeenWorlds;
  const int w1 = family              ? family->first_id + family->count
                 : o.split == "seen" ? kSeenWorlds
                                     : kWorldsPerSystem;
  std::vector<ExpertTask> all;
  // Problem-major: any prefix of the run (a job stopped early) covers every world evenly.
  for (int p = first; p < first + o.problems_per_world; ++p)
    for (int w = w0; w < w1; ++w) all.push_back({w, p, role});
  std::vector<ExpertTask> mine;
  for (std::size_t i = 0; i < all.size(); ++i)
    if (static_cast<int>(i % o.shard_count) == o.shard_index) mine.push_back(all[i]);
  return mine;
}

GenerateSummary generate_expert_data(const GenerateOptions& o) {
  ExpertConfig config = o.config;
  if (config.iterations <= 0) config.iterations = default_expert_iterations(config.system);
  visit_system(config.system,
               [&](auto s) { config.sst = resolve_sst_settings<decltype(s)>(config.sst); });
  const auto tasks = expert_tasks(o);

  // Worlds (copied into the dataset) and their problems, generated once per world.
  std::map<int, World> worlds;
  std::map<int, std::vector<Problem>> problems;
  int max_problem = 0;
  for (const auto& t : tasks) max_problem = std::max(max_problem, t.problem_id + 1);
  fs::create_directories(fs::path(o.out_dir) / "worlds");
  for (const auto& t : tasks) {
    if (worlds.count(t.world_id)) continue;
    const std::string base = world_base(o.worlds_dir, t.world_id);
    World w = load_world(base + ".json");
    if (w.system != config.system)
      fail(base + ".json",
           "world is for '" + w.system + "', dataset is for '" + config.system + "'");
    if (w.centers.empty())
      fail(base + ".json", "standard worlds need obstacles; this one has none");
    // A family's worlds are generated for, and only for, its split.
    if ((find_world_family(w.split) || find_world_family(o.split)) && w.split != o.split)
      fail(base + ".json", "world's split is '" + w.split + "', asked for --split " + o.split);
    const std::string out_base = world_base((fs::path(o.out_dir) / "worlds").string(), t.world_id);
    write_file_atomic(out_base + ".json", read_text_file(base + ".json"));
    if (fs::exists(base + ".voxels.npy"))
      write_file_atomic(out_base + ".voxels.npy", read_text_file(base + ".voxels.npy"));
    if (w.id < 0) w.id = t.world_id;
    worlds[t.world_id] = w;
    problems[t.world_id] = generate_problems(w, max_problem, config.problem_seed);
  }

  // Configuration: a dataset folder holds one configuration only.
  const std::string config_path = (fs::path(o.out_dir) / "config.json").string();
  if (fs::exists(config_path)) {
    const ExpertConfig existing = ExpertConfig::from_json(read_json_file(config_path), config_path);
    if (existing.to_json() != config.to_json())
      fail(config_path,
           "existing data was made with a different configuration: " + existing.to_json().dump() +
               " (asked: " + config.to_json().dump() + ")");
  } else {
    write_file_atomic(config_path, config.to_json().dump(1) + "\n");
  }

  GenerateSummary summary;
  summary.tasks = static_cast<int>(tasks.size());
  std::vector<ExpertTask> todo;
  // Done: a per-problem record file, or the problem's line in its world's packed shard.
  std::map<std::pair<std::string, int>, std::map<int, Json>> shards;
  const auto packed = [&](const ExpertTask& t) -> const Json* {
    auto [it, fresh] = shards.try_emplace({t.role, t.world_id});
    if (fresh)
      for (Json& r : load_world_records(o.out_dir, t.role, t.world_id))
        it->second.emplace(r.value("problem", -1), std::move(r));
    const auto f = it->second.find(t.problem_id);
    return f == it->second.end() ? nullptr : &f->second;
  };
  for (const auto& t : tasks) {
    const std::string path = record_path(o.out_dir, t);
    std::optional<Json> file;
    if (fs::exists(path)) file = read_json_file(path);  // a corrupt record is reported
    const Json* j = file ? &*file : packed(t);
    if (j) {
      if (j->value("config", Json()) != config.to_json())
        fail(file ? path : record_shard_path(o.out_dir, t.role, t.world_id),
             "record of problem " + std::to_string(t.problem_id) +
                 " was made with a different configuration");
      ++summary.already_done;
      if (j->value("solved", false)) ++summary.solved;
    } else {
      todo.push_back(t);
    }
  }

  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  Progress progress("expert " + config.system, todo.size(), o.progress);
  const int threads = o.threads > 0 ? o.threads : std::max(1u, std::thread::hardware_concurrency());
  std::exception_ptr error;
  auto worker = [&] {
    try {
      for (std::size_t i = next++; i < todo.size(); i = next++) {
        const ExpertTask& t = todo[i];
        const Problem& p = problems.at(t.world_id)[t.problem_id];
        const Json rec = visit_system(config.system, [&](auto s) {
          return run_expert<decltype(s)>(worlds.at(t.world_id), p, t, config);
        });
        write_file_atomic(record_path(o.out_dir, t), rec.dump() + "\n");
        std::lock_guard<std::mutex> lock(mutex);
        ++summary.ran;
        if (rec["solved"].get<bool>()) ++summary.solved;
        summary.cpu_seconds += rec["time_s"].get<double>();
        progress.advance(1, "solved " + std::to_string(summary.solved));
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!error) error = std::current_exception();
      next = todo.size();
    }
  };
  std::vector<std::thread> pool;
  for (int k = 0; k < threads; ++k) pool.emplace_back(worker);
  for (auto& th : pool) th.join();
  progress.finish();
  if (error) std::rethrow_exception(error);
  return summary;
}

void check_record(const Json& j, std::size_t nx, std::size_t nu, const std::string& where) {
  // Every field the packer and the statistics read is checked here, so a malformed record
  // stops them with its file named instead of being skipped or read as zeros.
  for (const char* k :
       {"world", "problem", "role", "solved", "states", "controls", "durations", "cost"})
    require_key(j, k, where);
  if (!j["role"].is_string() || (j["role"] != "train" && j["role"] != "test"))
    fail(where, "\"role\" must be \"train\" or \"test\" (got " + j["role"].dump() + ")");
  json_field<int>(j["world"], where + ": \"world\"", 0, 1e6);
  json_field<int>(j["problem"], where + ": \"problem\"", 0, 2147483647);
  const bool solved = json_field<bool>(j["solved"], where + ": \"solved\"", 0, 0);
  if (auto it = j.find("time_s"); it != j.end())
    json_field<double>(*it, where + ": \"time_s\"", 0, 1e9);
  if (auto it = j.find("iterations"); it != j.end())
    json_field<std::int64_t>(*it, where + ": \"iterations\"", 0, 1e15);
  if (!j["states"].is_array() || !j["controls"].is_array() || !j["durations"].is_array())
    fail(where, "\"states\", \"controls\" and \"durations\" must be lists");
  if (j["states"].size() != j["controls"].size() + 1 ||
      j["controls"].size() != j["durations"].size())
    fail(where, "record has inconsistent states/controls/durations lengths");
  if (solved) {
    json_field<double>(j["cost"], where + ": \"cost\"", 0, 1e9);
    require_number_array(require_key(j, "goal", where), "goal", where, nx);
    for (std::size_t i = 0; i < j["states"].size(); ++i)
      require_number_array(j["states"][i], "states[" + std::to_string(i) + "]", where, nx);
    for (std::size_t i = 0; i < j["controls"].size(); ++i) {
      require_number_array(j["controls"][i], "controls[" + std::to_string(i) + "]", where, nu);
      json_field<double>(j["durations"][i], where + ": durations[" + std::to_string(i) + "]", 0,
                         1e6);
    }
  }
}

std::vector<Json> load_records(const std::string& dir) {
  const fs::path root = fs::path(dir) / "records";
  if (!fs::exists(root)) fail(dir, "no records/ folder: not a dataset");
  const auto [nx, nu] = dataset_dims(dir);
  std::vector<Json> out;
  for (auto& [key, r] : read_store(root, nx, nu)) out.push_back(std::move(r.record));
  return out;
}

void pack_dataset(const std::string& dir) {
  std::vector<Json> records;
  for (auto& [key, r] : pack_store(dir)) records.push_back(std::move(r.record));
  const Json config = read_json_file((fs::path(dir) / "config.json").string());
  const std::string system = config.at("system").get<std::string>();
  const auto [nx, nu] = visit_system(system, [](auto s) {
    return std::pair<std::size_t, std::size_t>(decltype(s)::kStateDim, decltype(s)::kControlDim);
  });
  std::vector<double> states, controls, durations, costs, times, goals;
  std::vector<std::int64_t> world, problem, role, offsets{0}, iterations;
  int tried_train = 0, tried_test = 0, solved_train = 0, solved_test = 0;
  double cpu = 0;
  for (const Json& r : records) {
    const bool test = r["role"].get<std::string>() == "test";
    (test ? tried_test : tried_train)++;
    cpu += r.value("time_s", 0.0);
    if (!r["solved"].get<bool>()) continue;
    (test ? solved_test : solved_train)++;
    for (const Json& s : r["states"])
      for (std::size_t i = 0; i < nx; ++i) states.push_back(s.at(i).get<double>());
    for (const Json& u : r["controls"])
      for (std::size_t i = 0; i < nu; ++i) controls.push_back(u.at(i).get<double>());
    for (const Json& d : r["durations"]) durations.push_back(d.get<double>());
    for (std::size_t i = 0; i < nx; ++i) goals.push_back(r["goal"].at(i).get<double>());
    world.push_back(r["world"].get<std::int64_t>());
    problem.push_back(r["problem"].get<std::int64_t>());
    role.push_back(test ? 1 : 0);
    costs.push_back(r["cost"].get<double>());
    times.push_back(r.value("time_s", 0.0));
    iterations.push_back(r.value("iterations", std::int64_t{0}));
    offsets.push_back(offsets.back() + static_cast<std::int64_t>(r["states"].size()));
  }
  const std::size_t P = world.size();
  const std::string a = (fs::path(dir) / "arrays").string();
  fs::create_directories(a);
  write_npy(a + "/states.npy", {states.size() / nx, nx}, states);
  write_npy(a + "/controls.npy", {controls.size() / nu, nu}, controls);
  write_npy(a + "/durations.npy", {durations.size()}, durations);
  write_npy(a + "/path_offsets.npy", {offsets.size()}, offsets);
  write_npy(a + "/path_world.npy", {P}, world);
  write_npy(a + "/path_problem.npy", {P}, problem);
  write_npy(a + "/path_role.npy", {P}, role);
  write_npy(a + "/path_cost.npy", {P}, costs);
  write_npy(a + "/path_goal.npy", {P, nx}, goals);
  write_npy(a + "/path_iterations.npy", {P}, iterations);
  write_npy(a + "/path_time.npy", {P}, times);
  Json m;
  m["format"] = kDatasetFormat;
  m["system"] = system;
  m["config"] = config;
  m["paths"] = P;
  m["train"] = {{"tried", tried_train}, {"solved", solved_train}};
  m["test"] = {{"tried", tried_test}, {"solved", solved_test}};
  m["expert_cpu_seconds"] = cpu;
  m["state_dim"] = nx;
  m["control_dim"] = nu;
  m["layout"] =
      "path p: states rows path_offsets[p]..path_offsets[p+1]-1 (start first); its segments "
      "(controls, durations) rows path_offsets[p]-p .. path_offsets[p+1]-p-2; path_role 0=train "
      "1=test; worlds/world_XX.json and .voxels.npy are the worlds";
  write_file_atomic((fs::path(dir) / "manifest.json").string(), m.dump(1) + "\n");
}

void merge_datasets(const std::vector<std::string>& inputs, const std::string& out) {
  if (inputs.empty()) fail("data merge", "no input folders");
  Json config;
  for (const auto& in : inputs) {
    const std::string cp = (fs::path(in) / "config.json").string();
    const Json c = read_json_file(cp);
    if (config.is_null())
      config = c;
    else if (c != config)
      fail(cp, "configuration differs from " + inputs.front());
  }
  fs::create_directories(out);
  write_file_atomic((fs::path(out) / "config.json").string(), config.dump(1) + "\n");
  const auto [nx, nu] = dataset_dims(out);
  std::vector<fs::path> out_files;
  RecordStore merged;
  if (fs::exists(fs::path(out) / "records"))
    merged = read_store(fs::path(out) / "records", nx, nu, &out_files);
  for (const auto& in : inputs) {
    if (fs::equivalent(fs::path(in), fs::path(out))) continue;
    if (!fs::exists(fs::path(in) / "records")) fail(in, "no records/ folder: not a dataset");
    for (auto& [key, r] : read_store(fs::path(in) / "records", nx, nu))
      add_record(merged, std::move(r));
    const fs::path worlds = fs::path(in) / "worlds";
    if (!fs::exists(worlds)) continue;
    for (const auto& e : fs::recursive_directory_iterator(worlds)) {
      if (!e.is_regular_file()) continue;
      const fs::path dst = fs::path(out) / fs::relative(e.path(), in);
      if (fs::exists(dst)) continue;
      write_file_atomic(dst.string(), read_text_file(e.path().string()));
    }
  }
  write_shards(out, merged, out_files);
  pack_dataset(out);
}

std::string dataset_stats(const std::string& dir) {
  const auto records = load_records(dir);
  struct Acc {
    int tried = 0, solved = 0;
    std::vector<double> costs;
    double time = 0;
  };
  std::map<std::string, Acc> by_group;
  Acc total;
  for (const Json& r : records) {
    const std::string key =
        r["role"].get<std::string>() + " world " + std::to_string(r["world"].get<int>());
    for (Acc* a : {&by_group[key], &total}) {
      a->tried++;
      a->time += r.value("time_s", 0.0);
      if (r["solved"].get<bool>()) {
        a->solved++;
        a->costs.push_back(r["cost"].get<double>());
      }
    }
  }
  auto line = [](const std::string& name, Acc a) {
    std::sort(a.costs.begin(), a.costs.end());
    double mean = 0, sd = 0;
    for (double c : a.costs) mean += c / a.costs.size();
    for (double c : a.costs) sd += (c - mean) * (c - mean) / a.costs.size();
    char buf[256];
    if (a.costs.empty())
      std::snprintf(buf, sizeof buf, "%-16s tried %5d  solved %5d\n", name.c_str(), a.tried,
                    a.solved);
    else
      std::snprintf(buf, sizeof buf,
                    "%-16s tried %5d  solved %5d (%5.1f%%)  cost mean %7.2f ± %6.2f  median %7.2f  "
                    "[%6.2f, %7.2f]  cpu %8.1f s\n",
                    name.c_str(), a.tried, a.solved, 100.0 * a.solved / a.tried, mean,
                    std::sqrt(sd), a.costs[a.costs.size() / 2], a.costs.front(), a.costs.back(),
                    a.time);
    return std::string(buf);
  };
  std::string s;
  for (const auto& [k, a] : by_group) s += line(k, a);
  s += line("total", total);
  return s;
}

}  // namespace mpcmpnet
