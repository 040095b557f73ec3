#pragma once
// MPC-MPNet (Tree, Path, their ablations) and our SST as an ompl::base::Planner, so that an OMPL
// user runs them in one experiment with OMPL's SST and RRT (ompl::tools::Benchmark) on the
// problems of make_simple_setup (ompl/setup.hpp). Part of mpcmpnet::mpcmpnet (the planner
// registry), built when OMPL is found.
//
// Parameters are OMPL ParamSet entries, one per key of the planner's --params
// (docs/PLANNERS.md), declared with the planner's default for the world's system, plus
// "time_limit_cap" (s; the planner's own clock, on top of the termination condition) and
// "anytime" (keep improving until the termination condition).
#include <ompl/base/Planner.h>
#include <ompl/control/SpaceInformation.h>

#include <cstdint>
#include <string>
#include <vector>

#include "mpcmpnet/core/io.hpp"
#include "mpcmpnet/world/world.hpp"

namespace mpcmpnet {

class MpcMpnetPlanner : public ompl::base::Planner {
 public:
  // planner: a name of planner_names() ("mpnet-tree", "mpnet-path", "mpnet-tree-nolearn", "sst",
  // …); model: a model folder or TorchScript file ("" = the shipped models/<system>).
  MpcMpnetPlanner(const ompl::control::SpaceInformationPtr& si, const World& world,
                  const std::string& planner = "mpnet-tree", const std::string& model = "");
  ~MpcMpnetPlanner() override;

  ompl::base::PlannerStatus solve(const ompl::base::PlannerTerminationCondition& ptc) override;
  void clear() override;
  // The last solution's states, as a chain of vertices (our planners keep their trees inside).
  void getPlannerData(ompl::base::PlannerData& data) const override;

  // Each solve uses the next seed (seed, seed + 1, …), so Benchmark runs differ and repeat.
  void setSeed(std::uint64_t seed) { seed_ = seed; }
  const Json& plannerParams() const { return params_; }

 private:
  World world_;
  std::string planner_, model_;
  Json params_ = Json::object();
  std::uint64_t seed_ = 1;
  bool anytime_ = false;
  double time_limit_cap_ = 1e9;
  std::vector<std::vector<double>> last_states_;
  mutable std::vector<ompl::base::State*> data_states_;  // getPlannerData's, freed by clear()
  void free_data_states() const;
};

}  // namespace mpcmpnet
