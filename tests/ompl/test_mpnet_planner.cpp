// MPC-MPNet as an OMPL planner (ompl/mpnet_planner.hpp) over make_simple_setup's problems
// (ompl/setup.hpp): it solves inside OMPL, its parameters are OMPL ParamSet entries, its path
// replays through our verifier, and ompl::tools::Benchmark runs it next to OMPL's SST.
#include <gtest/gtest.h>

#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/control/PathControl.h>
#include <ompl/control/planners/sst/SST.h>
#include <ompl/control/spaces/RealVectorControlSpace.h>
#include <ompl/tools/benchmark/Benchmark.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "../temp_dir.hpp"
#include "mpcmpnet/ompl/mpnet_planner.hpp"
#include "mpcmpnet/ompl/setup.hpp"
#include "mpcmpnet/plan/verify.hpp"
#include "mpcmpnet/planners/planner.hpp"
#include "mpcmpnet/problems/problems.hpp"
#include "mpcmpnet/world/generate.hpp"

namespace mpcmpnet {
namespace {

namespace ob = ompl::base;
namespace oc = ompl::control;

// Our plan of OMPL's solution path (controls, durations, end states), for verify_plan.
Plan plan_from_path(const oc::PathControl& path, const World& w, const Problem& p) {
  const auto* csi = static_cast<const oc::SpaceInformation*>(path.getSpaceInformation().get());
  const int nu = static_cast<int>(csi->getControlSpace()->getDimension());
  PlanResult r;
  r.solved = true;
  r.cost = 0;
  for (std::size_t i = 0; i < path.getControlCount(); ++i) {
    PlanSegment seg;
    const double* cv = path.getControl(i)->as<oc::RealVectorControlSpace::ControlType>()->values;
    const double* sv = path.getState(i + 1)->as<ob::RealVectorStateSpace::StateType>()->values;
    seg.control.assign(cv, cv + nu);
    seg.duration = path.getControlDuration(i);
    seg.state.assign(sv, sv + p.start.size());
    r.cost += seg.duration;
    r.segments.push_back(seg);
  }
  return make_plan(w.system, w, "", p.start, p.goal, r, "mpcmpnet", 1);
}

TEST(MpcMpnetOmplPlanner, SolvesInsideOmplAndTheReplayVerifies) {
  const World w = generate_world("acrobot", 0);
  const Problem p = generate_problems(w, 1, 1).front();
  const oc::SimpleSetupPtr ss = make_simple_setup(w, p.start, p.goal);
  auto planner =
      std::make_shared<MpcMpnetPlanner>(ss->getSpaceInformation(), w, "mpnet-tree-nolearn");
  EXPECT_TRUE(planner->params().hasParam("goal_bias"));
  EXPECT_TRUE(planner->params().hasParam("stage1_iterations"));
  EXPECT_TRUE(planner->params().setParam("threads", "1"));
  EXPECT_EQ(planner->plannerParams().at("threads"), 1);
  EXPECT_FALSE(planner->params().setParam("no_such_key", "1"));
  ss->setPlanner(planner);
  ASSERT_EQ(ss->solve(30.0), ob::PlannerStatus::EXACT_SOLUTION);
  const auto& path = ss->getSolutionPath();
  ASSERT_GT(path.getControlCount(), 0u);
  const VerifyResult v = verify_plan(plan_from_path(path, w, p));
  EXPECT_TRUE(v.valid) << v.message;
  ob::PlannerData data(ss->getSpaceInformation());
  planner->getPlannerData(data);
  EXPECT_EQ(data.numVertices(), path.getStateCount());
}

TEST(MpcMpnetOmplPlanner, BenchmarkRunsItNextToOmplsSst) {
  const World w = generate_world("car", 0);
  const Problem p = generate_problems(w, 1, 1).front();
  const oc::SimpleSetupPtr ss = make_simple_setup(w, p.start, p.goal);
  ompl::tools::Benchmark b(*ss, "mpcmpnet_and_ompl");
  b.addPlanner(std::make_shared<MpcMpnetPlanner>(ss->getSpaceInformation(), w, "sst"));
  b.addPlanner(std::make_shared<oc::SST>(ss->getSpaceInformation()));
  ompl::tools::Benchmark::Request req(10.0, 1024.0, 2);
  req.displayProgress = false;
  b.benchmark(req);
  const test_support::TempDir scratch("mpcmpnet_ompl_benchmark");
  const std::string log = (scratch.path / "benchmark.log").string();
  ASSERT_TRUE(b.saveResultsToFile(log.c_str()));
  std::ifstream in(log);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("mpcmpnet:sst"), std::string::npos);
  const auto& planners = b.getRecordedExperimentData().planners;
  ASSERT_EQ(planners.size(), 2u);
  for (const auto& exp : planners) {
    ASSERT_EQ(exp.runs.size(), 2u) << exp.name;
    for (const auto& run : exp.runs) {
      const auto solved = run.find("solved BOOLEAN");
      ASSERT_NE(solved, run.end()) << exp.name;
      EXPECT_EQ(solved->second, "1") << exp.name;
    }
  }
}

}  // namespace
}  // namespace mpcmpnet
