#!/usr/bin/env python3
"""Plan a shipped acrobot problem with MPC-MPNetTree and the shipped model, verify it, save it.
Run from the repository root: PYTHONPATH=build/python python3 examples/plan.py"""
import mpcmpnet

world = mpcmpnet.load_world("data/worlds/acrobot/world_00.json")
problem = mpcmpnet.generate_problems(world, 1, seed=1)[0]
planner = "mpnet-tree" if "mpnet-tree" in mpcmpnet.planners() else "sst"
plan = mpcmpnet.plan(world, problem["start"], problem["goal"], planner=planner, time_limit=10)
print(plan, "in", round(plan.stats["time_s"], 3), "s;", len(plan.durations), "segments")
valid, message = plan.verify()
print("verify:", message)
plan.save("/tmp/mpcmpnet_example_plan.json")  # the CLI's format: mpcmpnet render --plan …
print("states array", plan.states.shape, "controls", plan.controls.shape)
