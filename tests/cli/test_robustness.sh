#!/usr/bin/env bash
# Hostile and malformed input over every subcommand: each case exits with the documented code
# and one stderr line naming the file or flag at fault and the problem; a forged plan never
# verifies; a failed bench run is not recorded as done. Usage: test_robustness.sh mpcmpnet root
set -uo pipefail
bin=$1; root=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
passed=0; failed=0
ok() { passed=$((passed + 1)); }
bad() { failed=$((failed + 1)); echo "FAIL: $*"; }
# expect CODE NEEDLE -- command…: exit code, NEEDLE in the output, and errors on one line
expect() {
  local code=$1 needle=$2; shift 3
  timeout 120 "$@" >"$tmp/out" 2>"$tmp/err"; local rc=$?
  if [ "$rc" != "$code" ]; then bad "exit $rc (want $code): $* :: $(head -c 300 "$tmp/err")"; return; fi
  if [ -n "$needle" ] && ! grep -qF -- "$needle" "$tmp/out" "$tmp/err"; then bad "no '$needle' in output of: $* :: $(head -c 300 "$tmp/err")"; return; fi
  if [ "$code" = 2 ] && [ "$(wc -l <"$tmp/err")" -ne 1 ]; then bad "error not one line: $* :: $(cat "$tmp/err")"; return; fi
  ok
}
# edit FILE PYTHON: rewrite a JSON file with a Python expression on `j`
edit() { python3 - "$1" "$2" <<'PY'
import json, sys
p, code = sys.argv[1], sys.argv[2]
j = json.load(open(p))
exec(code)
json.dump(j, open(p, "w"))
PY
}
W=$root/data/worlds
AW=$W/acrobot/world_00.json
CW=$W/car/world_00.json

# --- verify decides with the system's own dt, goal radius and bounds ---------------------------
"$bin" problems generate --world "$CW" --count 1 --seed 3 --out "$tmp/cp.jsonl" 2>/dev/null
"$bin" plan --world "$CW" --problems "$tmp/cp.jsonl" --id 0 --planner sst --time-limit 30 --seed 1 --out "$tmp/car.json" >/dev/null 2>&1 \
  && ok || bad "car plan for the verify cases"
cp "$tmp/car.json" "$tmp/car_dt.json"; edit "$tmp/car_dt.json" 'j["dt"] = 10'
expect 2 "car_dt.json: \"dt\" is 10 but car's is 0.002" -- "$bin" verify --plan "$tmp/car_dt.json"
"$bin" problems generate --world "$AW" --count 1 --seed 1 --out "$tmp/ap.jsonl" 2>/dev/null
"$bin" plan --world "$AW" --problems "$tmp/ap.jsonl" --id 0 --planner sst --time-limit 30 --seed 1 --out "$tmp/acro.json" >/dev/null 2>&1 \
  && ok || bad "acrobot plan for the verify cases"
cp "$tmp/acro.json" "$tmp/acro_cut.json"
edit "$tmp/acro_cut.json" 'j["segments"] = j["segments"][:5]; j["cost"] = sum(s["duration"] for s in j["segments"])'
expect 1 "from the goal (radius 2" -- "$bin" verify --plan "$tmp/acro_cut.json"
edit "$tmp/acro_cut.json" 'j["goal_radius"] = 1000'
expect 2 "\"goal_radius\" is 1000 but acrobot's is 2" -- "$bin" verify --plan "$tmp/acro_cut.json"
cp "$tmp/acro.json" "$tmp/acro_steps.json"; edit "$tmp/acro_steps.json" 'j["segments"][0]["steps"] = -5'
expect 2 "segment 0: \"steps\" must be a non-negative whole number, not -5" -- "$bin" verify --plan "$tmp/acro_steps.json"
cp "$tmp/acro.json" "$tmp/acro_long.json"; edit "$tmp/acro_long.json" 'j["segments"][0]["duration"] = 3e9 * 0.02; j["segments"][0].pop("steps")'
expect 2 "integration steps" -- "$bin" verify --plan "$tmp/acro_long.json"

# --- crashes ------------------------------------------------------------------------------------
mkdir -p "$tmp/ds"; cp -r "$root/data/acrobot/manifest.json" "$root/data/acrobot/arrays" "$root/data/acrobot/worlds" "$tmp/ds/"
python3 - "$tmp/ds/arrays/path_offsets.npy" <<'PY'
import struct, sys
p = sys.argv[1]; raw = bytearray(open(p, "rb").read())
n = struct.unpack("<H", raw[8:10])[0]; off = 10 + n   # version 1 header
raw[off + 8:off + 16] = struct.pack("<q", 10**9)      # path_offsets[1] far past the states
open(p, "wb").write(raw)
PY
expect 2 "path_offsets[1] = 1000000000" -- "$bin" data pairs --data "$tmp/ds" --out "$tmp/pairs_x"
expect 2 "path_offsets[1] = 1000000000" -- "$bin" evaluate --data "$tmp/ds" --paths 1
expect 2 "unknown system 'boat'" -- "$bin" data budget --system boat --worlds "$W/acrobot"
expect 2 "cannot open" -- "$bin" data budget --system acrobot --worlds "$tmp/no_worlds"
mkdir -p "$tmp/full_worlds"
python3 - "$tmp/full_worlds" <<'PY'
import json, sys
obs = [[x, y] for x in range(-25, 26, 5) for y in range(-35, 36, 5)]  # cars fit nowhere
for i in range(10):
    json.dump({"system": "car", "obstacle_width": 8, "obstacles": obs, "id": i},
              open(f"{sys.argv[1]}/world_{i:02d}.json", "w"))
PY
expect 2 "valid start/goal pairs" -- "$bin" data budget --system car --worlds "$tmp/full_worlds" --samples 1 --iterations 100

# --- hangs: every count is bounded -------------------------------------------------------------
expect 2 "--iterations: must be a whole number in [1," -- "$bin" data budget --system acrobot --worlds "$W/acrobot" --iterations -1
expect 2 "--count: must be a whole number in [0, 10000] (got 2000000000)" -- "$bin" problems generate --world "$AW" --count 2000000000
expect 2 "--problems-per-world: must be a whole number in [1, 10000]" -- "$bin" bench --worlds "$W/acrobot" --world-ids 0 --problems-per-world 2000000000 --planners sst --out "$tmp/b_big"

# --- bench: a run that ended in an error is not a result -----------------------------------------
mkdir -p "$tmp/model"; cp "$root/models/acrobot/model.json" "$tmp/model/"; echo "not weights" >"$tmp/model/weights.safetensors"
expect 1 "runs ended in an error" -- "$bin" bench --worlds "$W/acrobot" --world-ids 0 --problems-per-world 1 --planners mpnet-tree --params "mpnet-tree={\"model\":\"$tmp/model\"}" --time-limit 5 --out "$tmp/b_model" --quiet
cp "$root/models/acrobot/weights.safetensors" "$tmp/model/weights.safetensors"
expect 0 "running them again" -- "$bin" bench --worlds "$W/acrobot" --world-ids 0 --problems-per-world 1 --planners mpnet-tree --params "mpnet-tree={\"model\":\"$tmp/model\"}" --time-limit 5 --out "$tmp/b_model" --quiet
python3 -c 'import json,sys; r=[json.loads(l) for l in open(sys.argv[1])]; sys.exit(0 if len(r)==1 and r[0]["error"]=="" and r[0]["success"] else 1)' "$tmp/b_model/rows.jsonl" \
  && ok || bad "bench: the repaired run was not rerun and recorded once"

# --- bad values are refused, not replaced ------------------------------------------------------
P=(--world "$AW" --problems "$tmp/ap.jsonl" --id 0)
expect 2 '--params: "min_steps": must be a whole number in [1, 1000000] (got -5)' -- "$bin" plan "${P[@]}" --planner sst --params '{"min_steps":-5}'
expect 2 '--params: "delta_near": must be in [0, 1e+06] (got -1)' -- "$bin" plan "${P[@]}" --planner sst --params '{"delta_near":-1}'
expect 2 '--params: "min_steps": must be a whole number in [1, 1000000] (got 5.5)' -- "$bin" plan "${P[@]}" --planner sst --params '{"min_steps":5.5}'
expect 2 '--params: "max_steps": must be a whole number in [1, 1000000] (got 1e+12)' -- "$bin" plan "${P[@]}" --planner sst --params '{"max_steps":1e12}'
G=(data generate --system car --worlds "$W/car" --split seen --problems-per-world 1 --out "$tmp/g")
expect 2 "--iterations: must be a whole number in [1," -- "$bin" "${G[@]}" --iterations 0
expect 2 "--iterations: must be a whole number in [1," -- "$bin" "${G[@]}" --iterations -5
expect 2 "--threads: must be a whole number in [1, 1024] (got 0)" -- "$bin" "${G[@]}" --threads 0
expect 2 "--threads: must be a whole number in [1, 1024] (got -2)" -- "$bin" "${G[@]}" --threads -2
expect 2 "--first-problem: must be a whole number in [0, 20000] (got -10)" -- "$bin" "${G[@]}" --first-problem -10
expect 2 "--max-iterations: must be a whole number in [0," -- "$bin" plan "${P[@]}" --max-iterations -5
expect 2 "--cost-bound: must be a finite number (got nan)" -- "$bin" plan "${P[@]}" --anytime --cost-bound nan
expect 2 "--cost-bound: must be in [0, 1e+09] (got -5)" -- "$bin" plan "${P[@]}" --anytime --cost-bound -5
expect 2 "--time-limit: must be a finite number (got inf)" -- "$bin" plan "${P[@]}" --time-limit inf
expect 2 "--seed: must be a whole number of at least 0 (got -1)" -- "$bin" worlds generate --system car --seed -1 --out "$tmp/w"
printf '{"start":[0,0,0,0],"control":[1],"steps":3,"dt":1e308}\n' >"$tmp/dt.jsonl"
expect 2 "dt.jsonl:1: \"dt\": must be in [1e-09, 1] (got 1e+308)" -- "$bin" simulate --world "$AW" --cases "$tmp/dt.jsonl"
expect 2 "--samples: must be a whole number in [1, 1000] (got 0)" -- "$bin" data budget --system acrobot --worlds "$W/acrobot" --samples 0
expect 2 "pair option \"generator_interval\": must be in [0, 10000] (got -1)" -- "$bin" data pairs --data "$root/data/acrobot" --out "$tmp/pairs_y" --pairs '{"generator_interval":-1}'
(head -1 "$tmp/ap.jsonl"; head -1 "$tmp/ap.jsonl") >"$tmp/dup.jsonl"
expect 2 "dup.jsonl:2: problem id 0 appears twice in the file" -- "$bin" plan --world "$AW" --problems "$tmp/dup.jsonl" --id 0
printf '{"system":"car","obstacle_width":8,"obstacles":[[1e308,0]]}' >"$tmp/far.json"
expect 2 "far.json: obstacle 0: must be in [-1e+06, 1e+06] (got 1e+308)" -- "$bin" render --world "$tmp/far.json" --out "$tmp/far.svg"
cp "$tmp/acro.json" "$tmp/acro_oob.json"; edit "$tmp/acro_oob.json" 'j["start"][2] = 50'
expect 2 "acro_oob.json: start: [" -- "$bin" render --plan "$tmp/acro_oob.json" --out "$tmp/oob.svg"
mkdir -p "$tmp/d"; cp -r "$root/data/acrobot/config.json" "$tmp/d/"; mkdir -p "$tmp/d/records"
echo '{"world":0,"problem":1,"role":"train","solved":"yes","states":[[0,0,0,0]],"controls":[],"durations":[],"cost":0}' >"$tmp/d/records/bad.json"
expect 2 "bad.json: \"solved\": must be true or false" -- "$bin" data stats --data "$tmp/d"
echo '{"world":0,"problem":1,"role":"train","solved":true,"goal":[0,0,0,0],"states":[[0,0,0,0],[0,0]],"controls":[[1]],"durations":[0.1],"cost":0.1}' >"$tmp/d/records/bad.json"
expect 2 "bad.json: states[1] has 2 entries, expected 4" -- "$bin" data pack --data "$tmp/d"

# --- messages -----------------------------------------------------------------------------------
printf '{"system":"car","obstacle_width":1e999,"obstacles":[]}' >"$tmp/huge.json"
expect 2 "huge.json: malformed JSON" -- "$bin" render --world "$tmp/huge.json" --out "$tmp/h.svg"
expect 2 "--count: 'abc' is not a number" -- "$bin" problems generate --world "$AW" --count abc
expect 2 "unknown command 'frobnicate' (known:" -- "$bin" frobnicate

echo "$passed passed, $failed failed"
[ "$failed" = 0 ]
