#!/usr/bin/env bash
# Data-parallel training throughput (docs/scale.md): pldm_train's steps/s at world size 1 and 2 (1 torch thread per
# rank, on the loopback) against one process with 2 threads, and the gradient all-reduce's time and volume per
# step, for the fast and the faithful Two-Rooms models. steps/s is the run's last third (it logs every third).
# One JSON object per line on stdout, then a table on stderr. Changes no environment variable (OPENBLAS_* stay as
# set). Usage: scripts/bench_ddp.sh [out_dir] [fast_steps] [faithful_steps]; about 8 minutes on 2 cores.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
source "$here/scripts/common.sh"
pldm_source_devel
out="${1:-/tmp/pldm_bench_ddp}"
fast_steps="${2:-300}"
faithful_steps="${3:-30}"
rm -rf "$out" && mkdir -p "$out"
train="$(pldm_devel_dir)/lib/pldm/pldm_train"

# A copy of a shipped config with absolute paths, a given dataset and no checkpoints or probe in the timed window.
prepare() {  # name config dataset log_every
  sed -e "s#\.\./#$here/config/two_rooms/#g" -e '/^  transitions:/d' \
      -e "s#^  generate: .*#  dataset: $3#" -e 's/^  checkpoint_every: .*/  checkpoint_every: 100000/' \
      -e "s/^  log_every: .*/  log_every: $4/" -e '/^probe:/,$ s/^  enabled: .*/  enabled: false/' \
      "$here/config/two_rooms/train/$2.yaml" > "$out/$1.yaml"
  grep -q "dataset: $3" "$out/$1.yaml" || { echo "bench_ddp: could not point $2.yaml at $3" >&2; exit 1; }
}

# The datasets, generated once (20k transitions each: the timing does not depend on the dataset's size).
for cfg in fast:$((fast_steps / 3)) seqlen90_3M:$((faithful_steps / 3)); do
  every="${cfg#*:}" cfg="${cfg%%:*}"
  sed -e "s#\.\./#$here/config/two_rooms/#g" -e 's/^  transitions: .*//' \
      -e 's/^\(  generate: .*\)/\1\n  transitions: 20000/' "$here/config/two_rooms/train/$cfg.yaml" > "$out/gen_$cfg.yaml"
  "$train" --config "$out/gen_$cfg.yaml" --output "$out/gen_$cfg" --max-steps 1 > /dev/null 2>"$out/gen_$cfg.log"
  prepare "$cfg" "$cfg" "$out/gen_$cfg/dataset.npz" "$every"
done

port=$((29700 + $$ % 200))
run() {  # label config steps world threads
  local label="$1" cfg="$2" steps="$3" world="$4" threads="$5" dir="$out/$1"
  if [ "$world" -eq 1 ]; then
    "$train" --config "$out/$cfg.yaml" --output "$dir" --max-steps "$steps" --threads "$threads" \
        > "$dir.json" 2> "$dir.log"
  else
    port=$((port + 1))
    for r in $(seq $((world - 1)) -1 1); do
      WORLD_SIZE=$world RANK=$r MASTER_ADDR=127.0.0.1 MASTER_PORT=$port \
          "$train" --config "$out/$cfg.yaml" --output "$dir" --max-steps "$steps" --threads "$threads" \
          > /dev/null 2> "$dir.rank$r.log" &
    done
    WORLD_SIZE=$world RANK=0 MASTER_ADDR=127.0.0.1 MASTER_PORT=$port \
        "$train" --config "$out/$cfg.yaml" --output "$dir" --max-steps "$steps" --threads "$threads" \
        > "$dir.json" 2> "$dir.log"
    wait
  fi
  /usr/bin/python3 - "$label" "$cfg" "$world" "$threads" "$dir.json" "$dir/losses.csv" <<'PY'
import csv, json, sys
label, cfg, world, threads, path = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
r = json.loads(open(path).read().strip().splitlines()[-1])
dp = r.get("data_parallel", {})
# steps/s of the last logging window (the first third of the run warms up: allocations, caches)
last = list(csv.DictReader(open(sys.argv[6])))[-1]
out = {"bench": "ddp", "model": cfg, "world_size": world, "threads_per_rank": threads, "steps": r["steps"],
       "seconds": round(r["seconds"], 3), "steps_per_s": round(float(last["steps_per_s"]), 3),
       "steps_per_s_whole_run": round(r["steps"] / r["seconds"], 3)}
if dp:
    floats = dp["allreduce_floats"]
    out.update({"allreduce_ms_per_step": round(1000 * dp["allreduce_seconds"] / r["steps"], 3),
                "allreduce_share": round(dp["allreduce_seconds"] / r["seconds"], 4),
                "allreduce_floats": floats,
                # a ring all-reduce sends (and receives) 2 (W - 1) / W of the buffer per rank and step
                "bytes_sent_per_rank_step": int(4 * floats * 2 * (world - 1) / world)})
print(json.dumps(out), flush=True)
PY
}

{
  run fast_w1_t1 fast "$fast_steps" 1 1
  run fast_w2_t1 fast "$fast_steps" 2 1
  run fast_w1_t2 fast "$fast_steps" 1 2
  run faithful_w1_t1 seqlen90_3M "$faithful_steps" 1 1
  run faithful_w2_t1 seqlen90_3M "$faithful_steps" 2 1
  run faithful_w1_t2 seqlen90_3M "$faithful_steps" 1 2
} | tee "$out/results.jsonl"

/usr/bin/python3 - "$out/results.jsonl" >&2 <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
print("| model | ranks x threads | steps/s | all-reduce ms/step | all-reduce share | MB sent per rank and step |")
print("|---|---|---|---|---|---|")
for r in rows:
    ar = r.get("allreduce_ms_per_step")
    cells = ["-", "-", "-"] if ar is None else [
        "%.2f" % ar, "%.1f %%" % (100 * r["allreduce_share"]), "%.2f" % (r["bytes_sent_per_rank_step"] / 1e6)]
    print("| %s | %d x %d | %.2f | %s |" % (r["model"], r["world_size"], r["threads_per_rank"], r["steps_per_s"],
                                          " | ".join(cells)))
PY
