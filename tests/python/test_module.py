"""The Python module: systems, worlds, problems, planning, verification, datasets and errors.
Run by CTest (tests/CMakeLists.txt) with PYTHONPATH pointing at the built module."""
import json
import os
import threading

import numpy as np
import pytest

import mpcmpnet

ROOT = os.environ.get("MPCMPNET_ROOT", os.path.join(os.path.dirname(__file__), "..", ".."))


def test_systems_and_their_facts():
    assert mpcmpnet.systems() == ["acrobot", "cartpole", "car", "quadrotor", "dyncar"]
    car = mpcmpnet.system_info("car")
    assert car["state_dim"] == 3 and car["control_dim"] == 2
    assert car["state_lo"].shape == (3,) and np.all(car["state_lo"] < car["state_hi"])
    assert car["is_angle"] == [False, False, True]
    assert "sst" in mpcmpnet.planners() and "mpnet-tree-nolearn" in mpcmpnet.planners()


def test_worlds_match_the_shipped_files_and_voxelize():
    w = mpcmpnet.generate_world("car", 0)
    shipped = mpcmpnet.load_world(os.path.join(ROOT, "data/worlds/car/world_00.json"))
    assert np.array_equal(w.obstacles, shipped.obstacles)
    assert json.loads(w.to_json()) == json.loads(shipped.to_json())
    v = w.voxelize()
    assert v.dtype == np.float32 and v.ndim >= 2 and 0 < v.sum()
    held = mpcmpnet.generate_world("car", 100)
    assert held.id == 100


def test_simulate_stops_at_the_first_invalid_step():
    w = mpcmpnet.generate_world("acrobot", 0)
    states, valid = mpcmpnet.simulate(w, np.zeros(4), np.array([1.0]), 10)
    assert valid == 10 and states.shape == (11, 4)
    assert np.array_equal(states[0], np.zeros(4))
    _, valid = mpcmpnet.simulate(w, np.array([0, 0, 7.0, 0]), np.array([0.0]), 10)
    assert valid == 0  # the start is out of bounds


def test_plan_verify_save_and_the_cli_file_format(tmp_path):
    w = mpcmpnet.load_world(os.path.join(ROOT, "data/worlds/acrobot/world_00.json"))
    p = mpcmpnet.generate_problems(w, 1, seed=1)[0]
    plan = mpcmpnet.plan(w, p["start"], p["goal"], planner="sst", time_limit=20, seed=1)
    assert plan.solved
    assert plan.states.shape == (len(plan.durations) + 1, 4)
    assert plan.controls.shape == (len(plan.durations), 1)
    assert plan.cost == pytest.approx(plan.durations.sum())
    assert np.array_equal(plan.states[0], p["start"])
    assert plan.verify()[0]
    assert plan.stats["planner"] == "sst" and plan.stats["cost_history"]
    path = str(tmp_path / "plan.json")
    plan.save(path)
    assert mpcmpnet.verify(path)[0]
    assert json.load(open(path))["format"] == "mpcmpnet-plan-v1"
    again = mpcmpnet.plan(w, p["start"], p["goal"], planner="sst", time_limit=20, seed=1)
    assert np.array_equal(again.states, plan.states)  # same seed, same plan


def test_search_tree(tmp_path):
    w = mpcmpnet.load_world(os.path.join(ROOT, "data/worlds/acrobot/world_00.json"))
    p = mpcmpnet.generate_problems(w, 1, seed=1)[0]
    plan = mpcmpnet.plan(w, p["start"], p["goal"], planner="sst", time_limit=20, seed=1,
                         save_tree=True)
    t = plan.tree
    n = plan.stats["tree_size"]
    assert t["state"].shape == (n, 4) and t["parent"].dtype == np.int64
    assert t["parent"][0] == -1 and np.all(t["parent"][1:] < np.arange(1, n))
    assert np.array_equal(t["state"][0], p["start"]) and np.all(t["cost"][1:] > 0)
    path = str(tmp_path / "tree.json")
    plan.save(path)
    assert len(json.load(open(path))["tree"]["nodes"]) == n
    assert mpcmpnet.load_plan(path).tree["parent"].shape == (n,)
    assert mpcmpnet.plan(w, p["start"], p["goal"], planner="sst", seed=1).tree is None


def test_ablation_planner_with_params():
    w = mpcmpnet.generate_world("acrobot", 0)
    p = mpcmpnet.generate_problems(w, 1, seed=1)[0]
    plan = mpcmpnet.plan(w, p["start"], p["goal"], planner="mpnet-tree-nolearn",
                         time_limit=20, params={"threads": 1})
    assert plan.solved and plan.verify()[0]


def test_planning_releases_the_gil():
    w = mpcmpnet.generate_world("car", 0)
    p = mpcmpnet.generate_problems(w, 1, seed=2)[0]
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(1)
            stop.wait(0.001)

    t = threading.Thread(target=tick)
    t.start()
    mpcmpnet.plan(w, p["start"], p["goal"], planner="sst", time_limit=0.3, anytime=True)
    stop.set()
    t.join()
    assert len(ticks) > 20  # the other thread ran while we planned


def test_errors_are_the_cli_one_line_messages(tmp_path):
    w = mpcmpnet.generate_world("acrobot", 0)
    with pytest.raises(mpcmpnet.Error, match="unknown planner 'rrt-star'"):
        mpcmpnet.plan(w, np.zeros(4), np.ones(4), planner="rrt-star")
    with pytest.raises(mpcmpnet.Error, match='"goal_bais" is not a parameter of sst'):
        mpcmpnet.plan(w, np.zeros(4), np.ones(4), params={"goal_bais": 0.1})
    with pytest.raises(mpcmpnet.Error, match="has 3 entries"):
        mpcmpnet.plan(w, np.zeros(3), np.ones(4))
    with pytest.raises(mpcmpnet.Error, match="cannot open"):
        mpcmpnet.load_world(str(tmp_path / "none.json"))
    with pytest.raises(mpcmpnet.Error, match="unknown system 'boat'"):
        mpcmpnet.system_info("boat")


def test_datasets_as_arrays():
    d = mpcmpnet.load_dataset(os.path.join(ROOT, "data/acrobot"))
    assert d["system"] == "acrobot"
    offsets, states = d["path_offsets"], d["states"]
    assert offsets.dtype == np.int64 and offsets[0] == 0 and offsets[-1] == states.shape[0]
    assert states.shape[1] == 4
