#pragma once
// Expert demonstrations (docs/SYSTEMS.md, "SST defaults and the expert"; docs/DATA.md): SST
// runs on every (world, problem) and its best solution within an iteration budget is stored,
// one JSON record per problem, written atomically. The record for (world, problem) depends only
// on the seed and the configuration, never on order, shard or thread count, so a killed run
// resumes where it stopped and shards merge exactly.
// `pack_dataset` turns the records into NumPy arrays + manifest.json (docs/FORMATS.md).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/planners/sst.hpp"

namespace mpcmpnet {

inline constexpr const char* kDatasetFormat = "mpcmpnet-dataset-v1";
// Problem ids below this are reserved for test problems; training problems start here, so the
// two never overlap however far either set grows.
inline constexpr int kFirstTrainingProblemId = 1000;

struct ExpertConfig {
  std::string system;
  std::int64_t iterations = 0;     // SST budget per problem (0 = the system's default)
  std::uint64_t seed = 1;          // SST seeds derive from (seed, world, problem)
  std::uint64_t problem_seed = 1;  // problem generation seed
  SstSettings sst;                 // the system's SST defaults (docs/SYSTEMS.md)
  Json to_json() const;
  static ExpertConfig from_json(const Json& j, const std::string& where);
};

// Default iteration budgets (chosen from the cost-vs-budget study in docs/DATA.md).
std::int64_t default_expert_iterations(const std::string& system);

struct ExpertTask {
  int world_id = 0;
  int problem_id = 0;
  std::string role;  // "train" | "test"
};

struct GenerateOptions {
  std::string worlds_dir;      // world_XX.json (+ .voxels.npy)
  std::string out_dir;         // data/<system>
  std::string split = "seen";  // seen: worlds 0–9, unseen: 10–11, or a world family's name
  std::string role;            // train | test ("" = train for seen, test for unseen)
  int problems_per_world = 0;
  int first_problem = -1;  // −1: 0 for test, kFirstTrainingProblemId for train
  int shard_index = 0, shard_count = 1;
  int threads = 0;  // 0 = hardware concurrency
  bool progress = true;
  ExpertConfig config;
};

struct GenerateSummary {
  int tasks = 0, already_done = 0, ran = 0, solved = 0;
  double cpu_seconds = 0;
};

std::vector<ExpertTask> expert_tasks(const GenerateOptions& o);
GenerateSummary generate_expert_data(const GenerateOptions& o);

// The record store (docs/DATA.md): while the expert runs, one file per problem,
// records/<role>/wXX/pYYYYY.json, written atomically (the resumable working format); packed, one
// shard per world, records/<role>/wXX.jsonl, one record per line in problem order (what is
// committed). A problem may be in both only with the same record; readers merge them.
std::string record_path(const std::string& dir, const ExpertTask& t);
std::string record_shard_path(const std::string& dir, const std::string& role, int world);
// Moves the per-problem files into their shards (each shard written atomically before the
// files it holds are removed). pack_dataset calls it.
void pack_record_shards(const std::string& dir);
// The records of one role and world from both forms, in problem order (not checked beyond
// their role, world and problem: see check_record).
std::vector<Json> load_world_records(const std::string& dir, const std::string& role, int world);

// Reads every record under dir/records (errors name the file), sorted by (role, world, problem).
// Checks one expert record (types, ranges, shapes for state and control sizes nx, nu); errors
// name `where`. load_records applies it to every record it reads.
void check_record(const Json& j, std::size_t nx, std::size_t nu, const std::string& where);
std::vector<Json> load_records(const std::string& dir);
// Packs the record shards, then writes dir/arrays/*.npy and dir/manifest.json from the records.
void pack_dataset(const std::string& dir);
// Joins the records (and worlds) of several dataset folders (shards) into out's record shards,
// checking configurations match and that a problem in two inputs has the same record, then packs.
void merge_datasets(const std::vector<std::string>& inputs, const std::string& out);
std::string dataset_stats(const std::string& dir);

}  // namespace mpcmpnet
