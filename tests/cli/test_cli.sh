#!/usr/bin/env bash
# End-to-end checks of the CLI: exit codes, one-line errors, file formats, determinism,
# resumable data generation. Usage: test_cli.sh path/to/mpcmpnet repo_root
set -uo pipefail
bin=$1; root=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
passed=0; failed=0
ok() { passed=$((passed + 1)); }
bad() { failed=$((failed + 1)); echo "FAIL: $*"; }
# expect CODE NEEDLE -- command…: exit code and (for errors) a single stderr line containing NEEDLE
expect() {
  local code=$1 needle=$2; shift 3
  "$@" >"$tmp/out" 2>"$tmp/err"; local rc=$?
  if [ "$rc" != "$code" ]; then bad "exit $rc (want $code): $* :: $(head -c 300 "$tmp/err")"; return; fi
  if [ -n "$needle" ] && ! grep -q -- "$needle" "$tmp/out" "$tmp/err"; then bad "no '$needle' in output of: $*"; return; fi
  if [ "$code" = 2 ] && [ "$(wc -l <"$tmp/err")" -ne 1 ]; then bad "error not one line: $*"; return; fi
  ok
}

W=$root/data/worlds
# The registered systems, for scripts: every one has its standard worlds shipped.
expect 0 "dyncar     dynamic car  state  5  control 2" -- "$bin" systems
"$bin" systems --names >"$tmp/systems"
[ "$(head -1 "$tmp/systems")" = acrobot ] && [ "$(wc -l <"$tmp/systems")" -ge 5 ] && ok || bad "systems --names: $(tr '\n' ' ' <"$tmp/systems")"
while read -r s; do [ -f "$W/$s/world_00.json" ] && ok || bad "no shipped worlds for $s"; done <"$tmp/systems"
# Worlds: deterministic and identical to the shipped ones.
expect 0 "wrote 12" -- "$bin" worlds generate --system car --out "$tmp/worlds_car"
for i in 00 05 11; do
  cmp -s "$tmp/worlds_car/world_$i.json" "$W/car/world_$i.json" && ok || bad "car world $i differs from the shipped one"
  cmp -s "$tmp/worlds_car/world_$i.voxels.npy" "$W/car/world_$i.voxels.npy" && ok || bad "car voxels $i differ"
done
expect 2 "unknown system 'boat'" -- "$bin" worlds generate --system boat --out "$tmp/x"
# The held-out family: ids 100-119, identical to the shipped data/heldout worlds.
expect 0 "wrote 20" -- "$bin" worlds generate --system car --family heldout --out "$tmp/heldout_car"
for i in 100 119; do
  cmp -s "$tmp/heldout_car/world_$i.json" "$root/data/heldout/worlds/car/world_$i.json" && ok || bad "held-out car world $i differs from the shipped one"
done
expect 2 "--family: must be one of standard, heldout, validation" -- "$bin" worlds generate --system car --family test --out "$tmp/x"
expect 2 "their role is test" -- "$bin" data generate --system car --worlds "$tmp/heldout_car" --split heldout --role train --problems-per-world 1 --out "$tmp/x"
mkdir -p "$tmp/worlds_car_as_heldout"; cp "$W/car/world_00.json" "$tmp/worlds_car_as_heldout/world_100.json"
expect 2 "split is 'seen', asked for --split heldout" -- "$bin" data generate --system car --worlds "$tmp/worlds_car_as_heldout" --split heldout --problems-per-world 1 --out "$tmp/x"
# The validation family: ids 200-219, identical to the shipped data/validation worlds; a held-out
# world is not a validation one.
expect 0 "wrote 20" -- "$bin" worlds generate --system car --family validation --out "$tmp/val_car"
for i in 200 219; do
  cmp -s "$tmp/val_car/world_$i.json" "$root/data/validation/worlds/car/world_$i.json" && ok || bad "validation car world $i differs from the shipped one"
done
expect 2 "their role is test" -- "$bin" data generate --system car --worlds "$tmp/val_car" --split validation --role train --problems-per-world 1 --out "$tmp/x"
cp "$tmp/heldout_car/world_100.json" "$tmp/val_car/world_200.json"
expect 2 "split is 'heldout', asked for --split validation" -- "$bin" data generate --system car --worlds "$tmp/val_car" --split validation --problems-per-world 1 --out "$tmp/x"
expect 2 "--split: must be one of seen, unseen, heldout, validation" -- "$bin" data generate --system car --worlds "$tmp/val_car" --split train --problems-per-world 1 --out "$tmp/x"

# Problems.
expect 0 '"id":2' -- "$bin" problems generate --world "$W/acrobot/world_00.json" --count 3 --seed 1
"$bin" problems generate --world "$W/acrobot/world_00.json" --count 3 --seed 1 --out "$tmp/p.jsonl" 2>/dev/null
[ "$(wc -l <"$tmp/p.jsonl")" = 3 ] && ok || bad "problems file has wrong line count"
expect 2 "cannot open" -- "$bin" problems generate --world "$tmp/none.json" --count 3

# The -nolearn ablations plan without a model, and refuse one.
expect 0 "solved" -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner mpnet-tree-nolearn --time-limit 20 --seed 1 --out "$tmp/nolearn.json"
expect 0 "valid" -- "$bin" verify --plan "$tmp/nolearn.json"
expect 2 "uses no network" -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner mpnet-path-nolearn --time-limit 1 --seed 1 --model "$root/models/acrobot" --out "$tmp/x.json"

# Simulate.
printf '{"start":[0,0,0,0],"control":[1],"steps":0}\n{"start":[0,0,7,0],"control":[0],"steps":10}\n{"start":[0,0,0,0],"control":[0.5],"steps":50,"dt":0.01}\n' >"$tmp/cases.jsonl"
expect 0 '"start_valid":true,"valid_steps":0' -- "$bin" simulate --world "$W/acrobot/world_00.json" --cases "$tmp/cases.jsonl"
grep -q '"start_valid":false,"valid_steps":0,"state":\[0.0,0.0,7.0,0.0\]' "$tmp/out" && ok || bad "out-of-bounds start not reported"
[ "$(wc -l <"$tmp/out")" = 3 ] && ok || bad "simulate: one line per case"
printf '{"start":[0,0,0],"control":[1],"steps":3}\n' >"$tmp/bad1.jsonl"
expect 2 "bad1.jsonl:1: start has 3 entries, expected 4" -- "$bin" simulate --world "$W/acrobot/world_00.json" --cases "$tmp/bad1.jsonl"
printf '{"start":[0,0,0,0],"control":[1],"steps":-3}\n' >"$tmp/bad2.jsonl"
expect 2 "steps" -- "$bin" simulate --world "$W/acrobot/world_00.json" --cases "$tmp/bad2.jsonl"
printf '{"start":[0,0,0,0],"control":[NaN],"steps":3}\n' >"$tmp/bad3.jsonl"
expect 2 "malformed JSON line" -- "$bin" simulate --world "$W/acrobot/world_00.json" --cases "$tmp/bad3.jsonl"
printf '{"system":"car","obstacle_width":8,"obstacles":[[1,2,3]]}' >"$tmp/badworld.json"
expect 2 "badworld.json: obstacle 0 has 3 entries, expected 2" -- "$bin" simulate --world "$tmp/badworld.json" --cases "$tmp/cases.jsonl"

# Plan with our SST and OMPL's SST, then verify; tampering is caught.
expect 0 "solved" -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner sst --time-limit 20 --seed 1 --out "$tmp/plan.json"
expect 0 "valid: ok" -- "$bin" verify --plan "$tmp/plan.json"
expect 0 "solved" -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner ompl-sst --time-limit 30 --seed 1 --out "$tmp/plan_ompl.json"
expect 0 "valid: ok" -- "$bin" verify --plan "$tmp/plan_ompl.json"
# Ten more steps of the first control (duration and steps agree): the replay no longer matches.
python3 -c 'import json,sys; p=json.load(open(sys.argv[1])); s=p["segments"][0]; s["duration"]+=10*p["dt"]; s["steps"]+=10; p["cost"]+=10*p["dt"]; json.dump(p,open(sys.argv[2],"w"))' "$tmp/plan.json" "$tmp/tampered.json"
expect 1 "invalid:" -- "$bin" verify --plan "$tmp/tampered.json"
echo '{"system": "acrobot"' >"$tmp/broken_plan.json"
expect 2 "malformed JSON" -- "$bin" verify --plan "$tmp/broken_plan.json"
expect 2 "unknown planner 'rrt-star'" -- "$bin" plan --world "$W/acrobot/world_00.json" --start 0,0,0,0 --goal 1,1,0,0 --planner rrt-star
expect 2 "start" -- "$bin" plan --world "$W/car/world_00.json" --start "$(python3 -c 'import json;print(",".join(map(str,json.load(open("'"$W"'/car/world_00.json"))["obstacles"][0]+[0])))')" --goal 0,0,0 --planner sst
car_start=$("$bin" problems generate --world "$W/car/world_00.json" --count 1 | python3 -c 'import json,sys;print(",".join(map(str,json.loads(sys.stdin.readline())["start"])))')
expect 2 "goal: \[0, 40, 0\] is outside" -- "$bin" plan --world "$W/car/world_00.json" --start "$car_start" --goal 0,40,0 --planner sst
expect 2 "time-limit" -- "$bin" plan --world "$W/acrobot/world_00.json" --start 0,0,0,0 --goal 1,1,0,0 --time-limit 0
expect 2 "is not a number" -- "$bin" plan --world "$W/acrobot/world_00.json" --start 0,0,x,0 --goal 1,1,0,0
expect 2 "has 3 entries" -- "$bin" plan --world "$W/acrobot/world_00.json" --start 0,0,0 --goal 1,1,0,0
expect 2 '"goal_bais" is not a parameter of sst' -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner sst --params '{"goal_bais":0.05}'
expect 2 '"prune_displaced": must be true or false' -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner sst --params '{"prune_displaced":3}'
expect 0 "solved" -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner sst --params '{"prune_displaced":false}' --time-limit 20 --seed 1 --out "$tmp/plan_keep.json"
expect 0 "valid: ok" -- "$bin" verify --plan "$tmp/plan_keep.json"

# Learned planners: a missing or mismatched model is a clear error.
expect 2 "does not exist" -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner mpnet-tree --model "$tmp/no_model"
expect 2 '"explore_shrink": must be in \[1e-09, 1\] (got 1.5)' -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner mpnet-tree --params '{"explore_shrink":1.5}'
expect 2 '"explore_shrink_stalled": must be a whole number in \[0, 1000000000\] (got -1)' -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner mpnet-tree --params '{"explore_shrink_stalled":-1}'
expect 2 '"explore_learned_every": must be a whole number in' -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner mpnet-tree --params '{"explore_learned_every":-1}'
expect 2 '"explore_goal_bias": must be in \[0, 1\]' -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner mpnet-path --params '{"explore_goal_bias":1.5}'
expect 2 "explore_min_steps and explore_max_steps need 1 <= min <= max (got 500, 80)" -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner mpnet-tree --params '{"explore_min_steps":500}'
expect 2 '"explore_min_steps": must be a whole number in \[1, 1000000\] (got 0)' -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner mpnet-path --params '{"explore_min_steps":0}'
expect 2 '"goal_connect_radius": must be in \[0, 1e+09\]' -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner mpnet-tree --params '{"goal_connect_radius":-1}'
expect 2 '"polish_nodes": must be a whole number in \[0, 1000000000\] (got -3)' -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner mpnet-path --params '{"polish_nodes":-3}'
expect 2 '"improve_ratio": must be in \[0, 1e+09\] (got -1)' -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner mpnet-tree --params '{"improve_ratio":-1}'
# --list-params: every declared parameter with its type, range, default on the world's system
# (SST's steps resolved) and doc; the reference in docs/PLANNERS.md is generated from the same.
expect 0 "min_steps                int           \[1, 1e+06\]        5              shortest edge" -- "$bin" plan --world "$W/acrobot/world_00.json" --planner sst --list-params
expect 0 "goal_check_steps" -- "$bin" plan --system car --planner sst --list-params
expect 0 "| \`n_sample\` | int |" -- "$bin" plan --planner mpnet-tree --list-params --markdown
expect 2 "unknown system 'boat'" -- "$bin" plan --system boat --planner sst --list-params
expect 2 "give --world or --system" -- "$bin" plan --planner sst --list-params
expect 2 "--world: required" -- "$bin" plan --planner sst --start 0,0,0,0 --goal 1,1,0,0
(cd "$root" && scripts/params_reference.sh --check "$bin") && ok || bad "docs/PLANNERS.md: the parameter reference is not the generated one"
expect 0 "stage1_iterations" -- "$bin" plan --world "$W/car/world_00.json" --planner mpnet-tree --list-params
# One parser for --params (plan, bench's PLANNER=JSON, evaluate): malformed JSON or a non-object
# is one line, naming bench's planner.
expect 2 "malformed JSON" -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner sst --params '{"goal_bias":'
expect 2 "must be a JSON object" -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner sst --params '[1]'
expect 2 "sst: malformed JSON" -- "$bin" bench --worlds "$W/acrobot" --world-ids 0 --problems-per-world 1 --planners sst --params 'sst={' --out "$tmp/bench_badparams"
expect 2 "sst: must be a JSON object" -- "$bin" bench --worlds "$W/acrobot" --world-ids 0 --problems-per-world 1 --planners sst --params 'sst=3' --out "$tmp/bench_badparams"
expect 2 "generator_goals_per_state" -- "$bin" train --system car --data "$tmp/no_data" --out "$tmp/no_model_out" --pairs '{"generator_goals_per_state":-2}'
mkdir -p "$tmp/fake_model"; echo '{"format":"mpcmpnet-model-v1","system":"car"}' >"$tmp/fake_model/model.json"
expect 2 "model" -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner mpnet-path --model "$tmp/fake_model"
# Export: the shipped model as one TorchScript file, which --model loads and plans with in
# mpcmpnet-torch (`mpcmpnet export` runs there); `mpcmpnet` itself, without libtorch, names the
# way. `export --format folder` turns the module back into a folder `mpcmpnet` plans with.
tbin="$(dirname "$bin")/mpcmpnet-torch"
expect 0 "wrote" -- "$bin" export --model "$root/models/acrobot" --out "$tmp/acrobot.pt"
expect 2 "mpcmpnet-torch" -- "$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner mpnet-tree --model "$tmp/acrobot.pt" --time-limit 20 --seed 1
expect 0 "solved" -- "$tbin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner mpnet-tree --model "$tmp/acrobot.pt" --time-limit 20 --seed 1 --out "$tmp/plan_ts.json"
expect 0 "valid: ok" -- "$bin" verify --plan "$tmp/plan_ts.json"
expect 0 "weights.safetensors" -- "$bin" export --format folder --model "$tmp/acrobot.pt" --system acrobot --out "$tmp/acrobot_folder"
expect 2 "--format: must be torchscript or folder" -- "$bin" export --format onnx --model "$root/models/acrobot" --out "$tmp/x.onnx"
"$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner mpnet-tree --model "$root/models/acrobot" --time-limit 20 --seed 1 --out "$tmp/plan_folder.json" >/dev/null 2>&1
"$bin" plan --world "$W/acrobot/world_00.json" --problems "$tmp/p.jsonl" --id 0 --planner mpnet-tree --model "$tmp/acrobot_folder" --time-limit 20 --seed 1 --out "$tmp/plan_back.json" >/dev/null 2>&1
for p in plan_ts plan_back; do
  python3 -c 'import json,sys; a,b=(json.load(open(f)) for f in sys.argv[1:]); sys.exit(0 if a["segments"]==b["segments"] and a["stats"]["iterations"]==b["stats"]["iterations"] else 1)' "$tmp/plan_folder.json" "$tmp/$p.json" \
    && ok || bad "export: $p does not plan as the model folder does"
done
# `mpcmpnet` lists the commands it hands to mpcmpnet-torch, and their help comes from there.
expect 0 "runs mpcmpnet-torch" -- "$bin" --help
expect 0 "--extra-pairs" -- "$bin" train --help
# Planning, rendering and benchmarking do not load libtorch.
if command -v ldd >/dev/null; then
  ldd "$bin" | grep -q libtorch && bad "mpcmpnet links libtorch" || ok
fi
# Model diagnosis on shipped test paths with the shipped model.
expect 0 "G alone reaches the goal region in" -- "$bin" evaluate --data "$root/data/car" --paths 2
grep -q "discriminator: on [0-9]* path states, Spearman" "$tmp/out" && ok || bad "evaluate: no discriminator line"
expect 2 "must be test or train" -- "$bin" evaluate --data "$root/data/car" --role valid
# evaluate --params: the planner's keys (here its CEM samples) are used and named in the header;
# a key the planner does not have, or malformed JSON, is one error line.
expect 0 'CEM settings of mpnet-path with {"n_sample":8}' -- "$bin" evaluate --data "$root/data/car" --paths 1 --mode path --params '{"n_sample":8}'
expect 2 '"samples" is not a parameter of mpnet-tree' -- "$bin" evaluate --data "$root/data/car" --paths 1 --params '{"samples":8}'
expect 2 "malformed JSON" -- "$bin" evaluate --data "$root/data/car" --paths 1 --params '{"n_sample":'
expect 2 "model" -- "$bin" evaluate --data "$root/data/acrobot" --paths 1 --model "$tmp/fake_model"
expect 0 "train (validation split) paths" -- "$bin" evaluate --data "$root/data/car" --role train --split validation --paths 2
expect 2 "use it with --role train" -- "$bin" evaluate --data "$root/data/car" --split validation --paths 2
# A plan says which stage made its first solution (a learned planner: stages 1-3).
"$bin" problems generate --world "$W/car/world_00.json" --count 3 --out "$tmp/p_car.jsonl" >/dev/null 2>&1
expect 0 "first solution by stage" -- "$bin" plan --world "$W/car/world_00.json" --problems "$tmp/p_car.jsonl" --id 1 --planner mpnet-tree --seed 1 --out "$tmp/plan_stage.json"
python3 -c 'import json,sys; p=json.load(open(sys.argv[1])); s=[g["stage"] for g in p["segments"]]; t=p["stats"]["first_solution_stage_time_s"]; sys.exit(0 if set(s)<={1,2,3} and len(t)==3 and abs(sum(t)-p["cost"])<1e-6 else 1)' "$tmp/plan_stage.json" \
  && ok || bad "plan: segment stages or first_solution_stage_time_s missing"
# DAgger pairs: written, deterministic, refused by train for another system.
expect 0 "wrote $tmp/dag" -- "$bin" dagger --data "$root/data/car" --out "$tmp/dag" --paths 3 --chains 2
"$bin" dagger --data "$root/data/car" --out "$tmp/dag2" --paths 3 --chains 2 >/dev/null 2>&1
cmp -s "$tmp/dag/g_target.npy" "$tmp/dag2/g_target.npy" && ok || bad "dagger: two runs differ"
expect 2 "pairs are for 'car'" -- "$bin" train --system acrobot --data "$root/data/acrobot" --out "$tmp/m_dag" --extra-pairs "$tmp/dag" --epochs 1
expect 2 "no dagger.json" -- "$bin" train --system car --data "$root/data/car" --out "$tmp/m_dag" --extra-pairs "$tmp" --epochs 1
expect 2 "--shard" -- "$bin" dagger --data "$root/data/car" --out "$tmp/dag3" --shard 2/2

# Render: SVG and PNG.
expect 0 "wrote" -- "$bin" render --plan "$tmp/plan.json" --out "$tmp/plan.svg"
grep -q "</svg>" "$tmp/plan.svg" && ok || bad "render: not an SVG"
expect 0 "wrote" -- "$bin" render --world "$W/quadrotor/world_03.json" --out "$tmp/q.png"
[ "$(head -c 4 "$tmp/q.png" | od -An -c | tr -d ' ')" = "211PNG" ] && ok || bad "render: not a PNG"
# The search tree: plan --save-tree writes it into the plan file, render --tree draws it.
# (2000 iterations may not solve it: exit 1, the plan file and its tree are written all the same)
"$bin" plan --world "$W/car/world_00.json" --problems "$tmp/p_car.jsonl" --id 1 --planner sst --max-iterations 2000 --anytime --save-tree --out "$tmp/plan_tree.json" >/dev/null 2>&1
python3 -c 'import json,sys; p=json.load(open(sys.argv[1])); n=p["tree"]["nodes"]; sys.exit(0 if len(n)==p["stats"]["tree_size"] and n[0]["parent"]==-1 and all(0<=m["parent"]<i for i,m in enumerate(n) if i) else 1)' "$tmp/plan_tree.json" \
  && ok || bad "plan --save-tree: tree missing or malformed"
expect 0 "wrote" -- "$bin" render --plan "$tmp/plan_tree.json" --tree --out "$tmp/tree.svg"
grep -q 'class="tree-edges"' "$tmp/tree.svg" && ok || bad "render --tree: no tree drawn"
expect 2 "carries no search tree" -- "$bin" render --plan "$tmp/plan_stage.json" --tree --out "$tmp/x.svg"
expect 2 "--save-tree: needs --out" -- "$bin" plan --world "$W/car/world_00.json" --problems "$tmp/p_car.jsonl" --id 1 --save-tree
expect 2 "does not return its search tree" -- "$bin" plan --world "$W/car/world_00.json" --problems "$tmp/p_car.jsonl" --id 1 --planner ompl-rrt --time-limit 1 --save-tree --out "$tmp/x.json"

# Report: tables and box plots from a results folder; a missing folder is one error line.
expect 0 "wrote" -- "$bin" report "$root/tests/data/results_fixture" --out "$tmp/report/RESULTS.md"
grep -q "Table I" "$tmp/report/RESULTS.md" && ok || bad "report: no Table I"
grep -q "</svg>" "$tmp/report/results/time_acrobot.svg" && ok || bad "report: no box plot SVG"
expect 2 "no such folder" -- "$bin" report /nonexistent
# The held-out section on top of another report (the committed held-out results).
expect 0 "wrote" -- "$bin" report "$root/tests/data/results_fixture" --heldout "$root/results/heldout" --no-plans --out "$tmp/report2/RESULTS.md"
[ "$(grep -n '^## ' "$tmp/report2/RESULTS.md" | head -1 | cut -d: -f2-)" = "## Held-out" ] && ok || bad "report --heldout: the Held-out section is not first"
grep -q "Do the networks pay" "$tmp/report2/RESULTS.md" && ok || bad "report --heldout: no ablation sentence"
grep -q "</svg>" "$tmp/report2/results/time_to_cost_acrobot.svg" && ok || bad "report --heldout: no time-to-cost plot"
expect 2 "no such folder" -- "$bin" report "$root/tests/data/results_fixture" --heldout /nonexistent --out "$tmp/report3/RESULTS.md"

# Standard suites: a tiny quick suite (SST only, short limit) writes suite.json, per-part folders
# and plans; flags the suite fixes are refused.
expect 2 "unknown suite 'huge'" -- "$bin" bench --suite huge --out "$tmp/suite_x"
expect 2 "not used with --suite" -- "$bin" bench --suite quick --worlds "$W/acrobot" --out "$tmp/suite_x"
(cd "$root" && "$bin" bench --suite quick --systems acrobot --planners sst --time-limit 2 --out "$tmp/suite_q" --quiet >"$tmp/out" 2>"$tmp/err") \
  && ok || bad "bench --suite quick: $(head -c 300 "$tmp/err")"
[ -s "$tmp/suite_q/suite.json" ] && [ "$(wc -l <"$tmp/suite_q/acrobot/sst/rows.jsonl")" = 6 ] && ok || bad "quick suite: suite.json or 6 acrobot sst rows missing"
grep -q "^Experiment mpcmpnet_quick_acrobot" "$tmp/suite_q/acrobot/ompl.log" && grep -q "^1 planners" "$tmp/suite_q/acrobot/ompl.log" && ok || bad "quick suite: no combined OMPL log for the system"
p=$(ls "$tmp"/suite_q/acrobot/sst/plans/*.json 2>/dev/null | head -1)
(cd "$root" && [ -n "$p" ] && "$bin" verify --plan "$p" >/dev/null) && ok || bad "quick suite: saved plan missing or not valid"
# A second invocation resumes (no new rows) and keeps the first one's command in suite.json.
(cd "$root" && "$bin" bench --suite quick --systems acrobot --planners sst --time-limit 2 --jobs 1 --out "$tmp/suite_q" --quiet >/dev/null 2>&1) \
  && [ "$(wc -l <"$tmp/suite_q/acrobot/sst/rows.jsonl")" = 6 ] \
  && python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); sys.exit(0 if len(j["command"].splitlines()) == 2 and len(j["parts"]) == 1 else 1)' "$tmp/suite_q/suite.json" \
  && ok || bad "quick suite: resumed invocation lost rows or the first command"
# A skip recorded by an earlier invocation is dropped once that system runs; others stay.
python3 -c 'import json,sys; p=sys.argv[1]; j=json.load(open(p)); j["skipped"]=["acrobot: no expert test set in x","car: no expert test set in y"]; json.dump(j,open(p,"w"))' "$tmp/suite_q/suite.json"
(cd "$root" && "$bin" bench --suite quick --systems acrobot --planners sst --time-limit 2 --jobs 1 --out "$tmp/suite_q" --quiet >/dev/null 2>&1) \
  && python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); sys.exit(0 if j["skipped"] == ["car: no expert test set in y"] else 1)' "$tmp/suite_q/suite.json" \
  && ok || bad "quick suite: a stale skip of a system that ran was kept, or another skip was lost"

# Sharded bench: two shards merge into exactly the rows of the unsharded run (same keys), with
# one config; overlapping or mismatched folders are refused.
B=(bench --worlds "$W/acrobot" --world-ids 0,1 --problems-per-world 2 --planners sst --seeds 2 --time-limit 2 --quiet)
"$bin" "${B[@]}" --out "$tmp/b_all" >/dev/null 2>&1 && ok || bad "bench (unsharded) failed"
"$bin" "${B[@]}" --shard 0/2 --out "$tmp/b_s0" >/dev/null 2>&1 && "$bin" "${B[@]}" --shard 1/2 --out "$tmp/b_s1" >/dev/null 2>&1 && ok || bad "bench shards failed"
[ "$(wc -l <"$tmp/b_s0/rows.jsonl")" = 4 ] && [ "$(wc -l <"$tmp/b_s1/rows.jsonl")" = 4 ] && ok || bad "bench shards: not 4 runs each"
expect 0 "8 rows" -- "$bin" bench merge --inputs "$tmp/b_s0" "$tmp/b_s1" --out "$tmp/b_merged"
keys() { python3 -c 'import json,sys; print(sorted((r["planner"],r["world"],r["problem"],r["seed"]) for r in map(json.loads, open(sys.argv[1]))))' "$1"; }
[ "$(keys "$tmp/b_all/rows.jsonl")" = "$(keys "$tmp/b_merged/rows.jsonl")" ] && ok || bad "bench merge: the merged runs differ from the unsharded bench's"
grep -q "^Experiment mpcmpnet_bench" "$tmp/b_merged/ompl.log" && [ -s "$tmp/b_merged/summary.txt" ] && ok || bad "bench merge: no ompl.log or summary"
expect 2 "already holds results" -- "$bin" bench merge --inputs "$tmp/b_s0" --out "$tmp/b_merged"
"$bin" bench --worlds "$W/acrobot" --world-ids 0 --problems-per-world 1 --planners sst --time-limit 3 --quiet --out "$tmp/b_other" >/dev/null 2>&1
expect 2 "this results folder was made with" -- "$bin" bench merge --inputs "$tmp/b_s0" "$tmp/b_other" --out "$tmp/b_bad"
expect 2 "--shard: expected k/K" -- "$bin" "${B[@]}" --shard 2/2 --out "$tmp/b_x"

# Demo on every system: the first test problem of world 0 the expert solved, verified, drawn.
for s in acrobot cartpole car quadrotor; do
  expect 0 "the expert's cost on this problem" -- env -C "$root" "$bin" demo --system "$s" --out "$tmp/demo_$s"
  [ -s "$tmp/demo_$s/plan.svg" ] && [ ! -e "$tmp/demo_$s/plan.png" ] && ok || bad "demo $s: no picture (or a PNG not asked for)"
done

expect 0 "plan.png" -- env -C "$root" "$bin" demo --system car --png --out "$tmp/demo_png"
[ "$(head -c 4 "$tmp/demo_png/plan.png" | od -An -c | tr -d ' ')" = "211PNG" ] && ok || bad "demo --png: not a PNG"

# Steering.
expect 0 '"valid"' -- "$bin" steer --world "$W/acrobot/world_00.json" --start 0,0,0,0 --target 0.5,0.3,2,1 --seed 3
expect 2 "" -- "$bin" steer --world "$W/car/world_00.json" --start 0,0 --target 1,1,0
expect 2 "" -- "$bin" steer --world "$W/car/world_00.json" --start 0,99,0 --target 1,1,0

# Data: a killed run resumes to byte-identical records; shards merge to the unsharded result.
gen() { "$bin" data generate --system car --worlds "$W/car" --split seen --role train --problems-per-world 2 --iterations 3000 "$@"; }
gen --out "$tmp/d_full" --threads 2 >/dev/null 2>&1 && ok || bad "data generate failed"
# The program itself in the background (not a subshell around it): the kill must reach it, or it
# would go on writing while the resume runs.
"$bin" data generate --system car --worlds "$W/car" --split seen --role train --problems-per-world 2 --iterations 3000 --out "$tmp/d_killed" --threads 1 >/dev/null 2>&1 &
pid=$!; sleep 0.1; kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
gen --out "$tmp/d_killed" --threads 1 >/dev/null 2>"$tmp/resume_err" && ok || bad "resume failed: $(tail -1 "$tmp/resume_err")"
gen --out "$tmp/d_s0" --shard 0/3 >/dev/null 2>&1; gen --out "$tmp/d_s1" --shard 1/3 >/dev/null 2>&1; gen --out "$tmp/d_s2" --shard 2/3 >/dev/null 2>&1
"$bin" data merge --inputs "$tmp/d_s0" "$tmp/d_s1" "$tmp/d_s2" --out "$tmp/d_merged" >/dev/null 2>&1 && ok || bad "merge failed"
# Every record, from the packed shards (records/<role>/wXX.jsonl) and any per-problem files.
strip_time() { find "$1/records" \( -name '*.json' -o -name '*.jsonl' \) -exec cat {} + | sed 's/"time_s":[^,}]*//' | sort | sha256sum; }
records_in() { find "$1/records" \( -name '*.json' -o -name '*.jsonl' \) -exec cat {} + | wc -l; }
[ "$(records_in "$tmp/d_full")" = 20 ] && ok || bad "d_full: expected 20 records, got $(records_in "$tmp/d_full")"
# Packed: one shard per world, no per-problem files left.
[ "$(find "$tmp/d_full/records" -name '*.jsonl' | wc -l)" = 10 ] && [ "$(find "$tmp/d_full/records" -name 'p*.json' | wc -l)" = 0 ] && ok || bad "records not packed into one shard per world"
[ "$(strip_time "$tmp/d_full")" = "$(strip_time "$tmp/d_killed")" ] && ok || bad "resumed records differ"
[ "$(strip_time "$tmp/d_full")" = "$(strip_time "$tmp/d_merged")" ] && ok || bad "merged shards differ"
for a in states controls durations path_offsets path_world path_problem path_cost; do
  cmp -s "$tmp/d_full/arrays/$a.npy" "$tmp/d_merged/arrays/$a.npy" && ok || bad "array $a differs after merge"
done
expect 0 "total" -- "$bin" data stats --data "$tmp/d_full"
first=$(find "$tmp/d_full/records" -name '*.jsonl' | sort | head -1)
head -c 100 "$first" >"$first.cut" && mv "$first.cut" "$first"
expect 2 "$(basename "$first"):1" -- "$bin" data stats --data "$tmp/d_full"
# A killed run leaves per-problem files beside the shards; the resumed run uses both.
gen --out "$tmp/d_more" --threads 1 >/dev/null 2>&1
rm "$tmp/d_more/records/train/w03.jsonl"
gen3() { "$bin" data generate --system car --worlds "$W/car" --split seen --role train --problems-per-world 3 --iterations 3000 "$@"; }
"$bin" data generate --system car --worlds "$W/car" --split seen --role train --problems-per-world 3 --iterations 3000 --out "$tmp/d_more" --threads 1 >/dev/null 2>&1 &
pid=$!; sleep 0.1; kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
expect 0 "" -- gen3 --out "$tmp/d_more" --threads 1
[ "$(records_in "$tmp/d_more")" = 30 ] && [ "$(find "$tmp/d_more/records" -name 'p*.json' | wc -l)" = 0 ] && ok || bad "resume over packed shards: $(records_in "$tmp/d_more") records"
expect 2 "different configuration" -- gen --out "$tmp/d_killed" --seed 9

echo "$passed passed, $failed failed"
[ "$failed" = 0 ]
