// The Python module `mpcmpnet`: systems, worlds, problems, planning, verification and datasets
// as NumPy arrays, over the same library the CLI uses (so a plan saved here is the CLI's file).
// Errors raise mpcmpnet.Error with the CLI's one-line text; planning releases the GIL.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "mpcmpnet/core/checked.hpp"
#include "mpcmpnet/core/error.hpp"
#include "mpcmpnet/core/npy.hpp"
#include "mpcmpnet/data/pairs.hpp"
#include "mpcmpnet/plan/plan.hpp"
#include "mpcmpnet/plan/verify.hpp"
#include "mpcmpnet/planning/planning.hpp"
#include "mpcmpnet/problems/problems.hpp"
#include "mpcmpnet/propagate/propagate.hpp"
#include "mpcmpnet/systems/registry.hpp"
#include "mpcmpnet/version.hpp"
#include "mpcmpnet/world/generate.hpp"
#include "mpcmpnet/world/voxel.hpp"

namespace py = pybind11;
using namespace mpcmpnet;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::string fixed3(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

Array to_array(const std::vector<double>& v) {
  Array a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

Array to_matrix(const std::vector<std::vector<double>>& rows, std::size_t width) {
  Array a({static_cast<py::ssize_t>(rows.size()), static_cast<py::ssize_t>(width)});
  double* out = a.mutable_data();
  for (const auto& r : rows)
    for (std::size_t i = 0; i < width; ++i) *out++ = r[i];
  return a;
}

std::vector<double> to_vector(const Array& a, const std::string& what) {
  if (a.ndim() != 1) fail(what, "must be a 1-D array (got " + std::to_string(a.ndim()) + "-D)");
  return std::vector<double>(a.data(), a.data() + a.size());
}

Json to_json(const py::handle& h) {
  // Plain Python values (dict, list, str, int, float, bool, None) through their JSON text.
  const py::object dumps = py::module_::import("json").attr("dumps");
  return Json::parse(dumps(h).cast<std::string>());
}

py::object from_json(const Json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

py::dict system_info(const std::string& name) {
  return visit_system(name, [](auto s) {
    using S = decltype(s);
    py::dict d;
    d["name"] = S::kName;
    d["state_dim"] = S::kStateDim;
    d["control_dim"] = S::kControlDim;
    d["workspace_dim"] = S::kWorkspaceDim;
    d["dt"] = S::kDt;
    d["goal_radius"] = S::kGoalRadius;
    d["state_lo"] = to_array({S::kStateLo.begin(), S::kStateLo.end()});
    d["state_hi"] = to_array({S::kStateHi.begin(), S::kStateHi.end()});
    d["control_lo"] = to_array({S::kControlLo.begin(), S::kControlLo.end()});
    d["control_hi"] = to_array({S::kControlHi.begin(), S::kControlHi.end()});
    d["is_angle"] = std::vector<bool>(S::kIsAngle.begin(), S::kIsAngle.end());
    return d;
  });
}

// States after each step of a constant control from `start` (row 0 = start), up to the first
// invalid step; returns (states, valid_steps).
py::tuple simulate(const World& w, const Array& start, const Array& control, int steps) {
  check_integer(steps, "steps", 0, 100'000'000);
  const std::vector<double> x0 = to_vector(start, "start"), u0 = to_vector(control, "control");
  return visit_system(w.system, [&](auto s) {
    using S = decltype(s);
    if (x0.size() != static_cast<std::size_t>(S::kStateDim))
      fail("start", "has " + std::to_string(x0.size()) + " entries, " + w.system + " states have " +
                        std::to_string(S::kStateDim));
    if (u0.size() != static_cast<std::size_t>(S::kControlDim))
      fail("control", "has " + std::to_string(u0.size()) + " entries, " + w.system +
                          " controls have " + std::to_string(S::kControlDim));
    typename S::State x;
    typename S::Control u;
    for (int i = 0; i < S::kStateDim; ++i) x[i] = x0[i];
    for (int i = 0; i < S::kControlDim; ++i) u[i] = u0[i];
    std::vector<std::vector<double>> rows{{x.begin(), x.end()}};
    int valid = 0;
    if (is_valid<S>(x, w))
      for (; valid < steps; ++valid) {
        if (propagate<S>(x, u, 1, w) != 1) break;
        rows.emplace_back(x.begin(), x.end());
      }
    return py::make_tuple(to_matrix(rows, S::kStateDim), valid);
  });
}

// Problems as Python sees them: a list of {"id", "start", "goal"}.
py::list problem_list(const std::vector<Problem>& problems) {
  py::list out;
  for (const Problem& p : problems) {
    py::dict d;
    d["id"] = p.id;
    d["start"] = to_array(p.start);
    d["goal"] = to_array(p.goal);
    out.append(d);
  }
  return out;
}

struct PyPlan {
  Plan plan;
  std::vector<CostSample> cost_history;
};

Array plan_states(const PyPlan& p) {
  std::vector<std::vector<double>> rows{p.plan.start};
  for (const auto& s : p.plan.segments) rows.push_back(s.state);
  return to_matrix(rows, p.plan.start.size());
}

PyPlan plan(const World& w, const Array& start, const Array& goal, const std::string& planner,
            double time_limit, std::uint64_t seed, const py::object& params,
            const std::string& model, bool anytime, double cost_bound, std::int64_t max_iterations,
            int threads, bool save_tree) {
  PlanQuery q;
  q.world = &w;
  q.start = to_vector(start, "start");
  q.goal = to_vector(goal, "goal");
  q.termination.time_limit_s = check_real(time_limit, "time_limit", 1e-6, 1e7);
  q.termination.stop_at_first_solution = !anytime;
  q.termination.cost_bound = check_real(cost_bound, "cost_bound", 0, 1e9);
  q.termination.max_iterations = check_integer(static_cast<double>(max_iterations),
                                               "max_iterations", 0, 1'000'000'000'000'000);
  q.seed = seed;
  q.model = model;
  q.threads = static_cast<int>(check_integer(threads, "threads", 0, 1024));
  q.params = params.is_none() ? Json::object() : to_json(params);  // run_planner checks them
  q.termination.return_tree = save_tree;
  PlanResult r;
  {
    py::gil_scoped_release release;  // other Python threads run while we plan
    r = run_planner(planner, q);
  }
  PyPlan out{make_plan(w.system, w, w.source_path, q.start, q.goal, r, planner, seed),
             r.cost_history};
  return out;
}

py::dict load_dataset(const std::string& dir) {
  const ExpertDataset d = load_expert_dataset(dir);  // checks every array against the others
  py::dict out;
  out["system"] = d.system;
  namespace fs = std::filesystem;
  for (const auto& f : fs::directory_iterator(fs::path(dir) / "arrays")) {
    if (f.path().extension() != ".npy") continue;
    const NpyArray a = read_npy(f.path().string());
    std::vector<py::ssize_t> shape(a.shape.begin(), a.shape.end());
    if (a.dtype == "<i8") {
      py::array_t<std::int64_t> arr(shape);
      const auto v = a.as_int64();
      std::copy(v.begin(), v.end(), arr.mutable_data());
      out[py::str(f.path().stem().string())] = arr;
    } else {
      Array arr(shape);
      const auto v = a.as_double();
      std::copy(v.begin(), v.end(), arr.mutable_data());
      out[py::str(f.path().stem().string())] = arr;
    }
  }
  return out;
}

}  // namespace

PYBIND11_MODULE(mpcmpnet, m) {
  m.doc() =
      "mpcmpnet: near-optimal kinodynamic motion planning with learned samplers (MPC-MPNet). "
      "Systems, worlds, problems, planners (SST, MPC-MPNet Tree/Path, their ablations, OMPL's "
      "SST/RRT), plan verification and expert datasets as NumPy arrays.";
  m.attr("__version__") = kVersion;
  static py::exception<Error> error(m, "Error");
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      error(e.what());
    } catch (const Json::exception& e) {
      error((std::string("malformed JSON: ") + e.what()).c_str());
    }
  });

  m.def(
      "systems",
      [] { return std::vector<std::string>(std::begin(kSystemNames), std::end(kSystemNames)); },
      "Names of the registered systems.");
  m.def("system_info", &system_info, py::arg("system"),
        "Dimensions, time step, goal radius, state and control bounds, angle flags of a system.");
  m.def("planners", &planner_names, "Planner names this build has.");

  py::class_<World>(m, "World", "Obstacles of one system's workspace (docs/FORMATS.md, World).")
      .def_readonly("system", &World::system)
      .def_readonly("id", &World::id)
      .def_readonly("obstacle_width", &World::obstacle_width)
      .def_readonly("path", &World::source_path)
      .def_property_readonly("obstacles",
                             [](const World& w) {
                               std::vector<std::vector<double>> rows;
                               for (const auto& c : w.centers)
                                 rows.emplace_back(c.begin(), c.begin() + w.dim);
                               return to_matrix(rows, static_cast<std::size_t>(w.dim));
                             })
      .def(
          "voxelize",
          [](const World& w) {
            const VoxelSpec spec = voxel_spec_for(w.system);
            const auto shape = voxel_shape(spec);
            const auto v = voxelize(w, spec);
            py::array_t<float> a(std::vector<py::ssize_t>(shape.begin(), shape.end()));
            std::copy(v.begin(), v.end(), a.mutable_data());
            return a;
          },
          "The coverage-fraction voxel grid the networks see.")
      .def(
          "save", [](const World& w, const std::string& path) { save_world(path, w); },
          py::arg("path"))
      .def("to_json", [](const World& w) { return world_to_json(w).dump(); })
      .def("__repr__", [](const World& w) {
        return "<mpcmpnet.World " + w.system + " id " + std::to_string(w.id) + ", " +
               std::to_string(w.centers.size()) + " obstacles>";
      });
  m.def("load_world", &load_world, py::arg("path"));
  m.def(
      "generate_world",
      [](const std::string& system, int id) {
        if (const WorldFamily* f = world_family_of_id(id))
          return generate_world(system, id, f->seed);
        check_integer(id, "id", 0, 11);
        return generate_world(system, id);
      },
      py::arg("system"), py::arg("id"),
      "A standard world (ids 0-11), a held-out one (100-119) or a validation one (200-219), as "
      "the shipped files.");

  m.def(
      "generate_problems",
      [](const World& w, int count, std::uint64_t seed) {
        check_integer(count, "count", 0, 10000);
        return problem_list(generate_problems(w, count, seed));
      },
      py::arg("world"), py::arg("count"), py::arg("seed") = kDefaultProblemSeed,
      "Valid, distinct start/goal pairs: a list of {id, start, goal}.");
  m.def(
      "load_problems",
      [](const std::string& path, const std::string& system) {
        return problem_list(load_problems(path, system));
      },
      py::arg("path"), py::arg("system"));

  m.def("simulate", &simulate, py::arg("world"), py::arg("start"), py::arg("control"),
        py::arg("steps"),
        "Constant control from start: (states after each valid step, row 0 = start; number of "
        "valid steps).");

  py::class_<PyPlan>(m, "Plan", "A plan: constant-control segments from the start.")
      .def_property_readonly("solved", [](const PyPlan& p) { return p.plan.solved; })
      .def_property_readonly("cost", [](const PyPlan& p) { return p.plan.cost; })
      .def_property_readonly("system", [](const PyPlan& p) { return p.plan.system; })
      .def_property_readonly("start", [](const PyPlan& p) { return to_array(p.plan.start); })
      .def_property_readonly("goal", [](const PyPlan& p) { return to_array(p.plan.goal); })
      .def_property_readonly("states", &plan_states,
                             "Segment end states, row 0 = the start (segments + 1 rows).")
      .def_property_readonly(
          "controls",
          [](const PyPlan& p) {
            std::vector<std::vector<double>> rows;
            for (const auto& s : p.plan.segments) rows.push_back(s.control);
            return to_matrix(rows, system_info(p.plan.system)["control_dim"].cast<std::size_t>());
          })
      .def_property_readonly("durations",
                             [](const PyPlan& p) {
                               std::vector<double> d;
                               for (const auto& s : p.plan.segments) d.push_back(s.duration);
                               return to_array(d);
                             })
      .def_property_readonly(
          "tree",
          [](const PyPlan& p) -> py::object {
            if (!p.plan.tree) return py::none();
            const PlanTree& t = *p.plan.tree;
            std::vector<std::vector<double>> states;
            std::vector<double> parent, cost;
            for (const PlanTreeNode& n : t.nodes) {
              states.push_back(n.state);
              parent.push_back(n.parent);
              cost.push_back(n.cost);
            }
            py::dict d;
            d["state"] = to_matrix(states, p.plan.start.size());
            d["parent"] = to_array(parent).attr("astype")("int64");
            d["cost"] = to_array(cost);
            return d;
          },
          "The search tree (plan(..., save_tree=True)) as {'state': nodes × state, 'parent': "
          "int64 (-1 for the root), 'cost': s from the start}, else None.")
      .def_property_readonly("stats",
                             [](const PyPlan& p) {
                               Json j = plan_to_json(p.plan, false)["stats"];
                               Json h = Json::array();
                               for (const auto& c : p.cost_history)
                                 h.push_back({c.time_s, c.cost, c.iteration});
                               j["cost_history"] = h;
                               return from_json(j);
                             })
      .def(
          "save",
          [](const PyPlan& p, const std::string& path, bool inline_world) {
            save_plan(path, p.plan, inline_world);
          },
          py::arg("path"), py::arg("inline_world") = false,
          "Writes the CLI's plan file (mpcmpnet verify/render read it).")
      .def("to_json", [](const PyPlan& p) { return plan_to_json(p.plan, true).dump(); })
      .def(
          "verify",
          [](const PyPlan& p) {
            const VerifyResult r = verify_plan(p.plan);
            return py::make_tuple(r.valid, r.message);
          },
          "Replays the plan with the system's own dynamics: (valid, message).")
      .def("__repr__", [](const PyPlan& p) {
        return "<mpcmpnet.Plan " + p.plan.stats.planner + " " +
               (p.plan.solved ? "solved, cost " + fixed3(p.plan.cost) + " s" : "unsolved") + ">";
      });

  m.def("plan", &plan, py::arg("world"), py::arg("start"), py::arg("goal"),
        py::arg("planner") = "sst", py::arg("time_limit") = 10.0, py::arg("seed") = 1,
        py::arg("params") = py::none(), py::arg("model") = "", py::arg("anytime") = false,
        py::arg("cost_bound") = 0.0, py::arg("max_iterations") = 0, py::arg("threads") = 0,
        py::arg("save_tree") = false,
        "Plans from start to goal in world (as `mpcmpnet plan`); params are the planner's "
        "--params keys (docs/PLANNERS.md); model a model folder (default: the shipped one); "
        "save_tree keeps the planner's final search tree (Plan.tree, as plan --save-tree).");
  m.def(
      "load_plan",
      [](const std::string& path) {
        return PyPlan{load_plan(path), {}};
      },
      py::arg("path"));
  m.def(
      "verify",
      [](const std::string& path) {
        const VerifyResult r = verify_plan(load_plan(path));
        return py::make_tuple(r.valid, r.message);
      },
      py::arg("path"), "Verifies a plan file: (valid, message), as `mpcmpnet verify`.");
  m.def("load_dataset", &load_dataset, py::arg("dir"),
        "A packed expert dataset (data/<system>) as a dict of NumPy arrays (docs/FORMATS.md).");
}
