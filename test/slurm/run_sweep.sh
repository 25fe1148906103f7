#!/usr/bin/env bash
# ctest: a tiny sweep (2 points x 2 seeds, 30 training steps, 2 episodes) through a real one-node Slurm cluster
# (cluster.sh): `pldm_experiment --backend slurm` end to end, the dataset job, the array and the collect job; the
# results equal the same sweep run locally; an array task cancelled with scancel is run again by a second
# submission, and only that one; `srun -n 2 pldm_train` trains data-parallel and writes the checkpoint the same two
# ranks write on the loopback. Skipped (exit 77) without root or Slurm.
# Usage: run_sweep.sh <dir of pldm_experiment> <output dir>
set -euo pipefail
export PATH=/usr/bin:/bin:/usr/sbin:/sbin:$PATH
here="$(cd "$(dirname "$0")" && pwd)"
bin="$1"
out="$2"
if [ "$(id -u)" -ne 0 ] || ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  echo "skipped: needs root and Debian's slurm-wlm and munge (scripts/install_deps.sh)"
  exit 77
fi
rm -rf "$out" && mkdir -p "$out"
trap 'bash "$here/cluster.sh" stop "$out/cluster"' EXIT
eval "$(bash "$here/cluster.sh" start "$out/cluster")"

cat > "$out/eval.yaml" <<YAML
planner: {num_samples: 100, max_horizon: 20}
eval: {level: easy, max_steps: 30, batch_envs: 4, record_paths: 0}
YAML
cat > "$out/exp.yaml" <<YAML
name: slurm_sweep
knob: latent size
train: $here/../data/tiny_train.yaml
eval: eval.yaml
seeds: [5, 6]
episodes: 2
max_steps: 30
points:
  - {label: "8", train: {model: {latent_dim: 8}}}
  - {label: "16", train: {model: {latent_dim: 16}}}
YAML
sweep() { "$bin/pldm_experiment" "$out/exp.yaml" --no-plot "$@"; }

# Waits until job $1 (and its array tasks) have left the queue.
wait_job() {
  for _ in $(seq 1 600); do
    [ -z "$(squeue -h -j "$1" 2>/dev/null)" ] && return 0
    sleep 0.5
  done
  echo "job $1 still queued after 300 s"; squeue; exit 1
}
job_of() { python3 -c "import json,sys; print(json.loads(sys.stdin.read().strip().splitlines()[-1])['$1'])"; }

sweep --output "$out/local" > "$out/local.log" 2>&1

echo "== the sweep as a job array"
sub="$(sweep --output "$out/slurm" --backend slurm --cpus-per-task 1 --time 0:10:00 2> "$out/submit.log")"
wait_job "$(job_of collect_job <<< "$sub")"
test -f "$out/slurm/slurm/logs/run_3_$(job_of array_job <<< "$sub").out" || { ls "$out/slurm/slurm/logs"; exit 1; }

echo "== a cancelled task, then a second submission"
sub="$(sweep --output "$out/cancel" --backend slurm --cpus-per-task 1 2> "$out/submit2.log")"
array="$(job_of array_job <<< "$sub")"
scancel "${array}_3"  # every task waits for the dataset job: task 3 is still pending
wait_job "$(job_of collect_job <<< "$sub")"
set +e
sweep --output "$out/cancel" --collect > "$out/collect.log" 2>&1
rc=$?
set -e
[ "$rc" -eq 3 ] || { cat "$out/collect.log"; echo "--collect exited $rc with a run cancelled (want 3)"; exit 1; }
grep -q "not done: run 3" "$out/collect.log" || { cat "$out/collect.log"; exit 1; }
sub="$(sweep --output "$out/cancel" --backend slurm --cpus-per-task 1 2> "$out/submit3.log")"
grep -q "(tasks 3)" "$out/submit3.log" || { cat "$out/submit3.log"; echo "only run 3 must be submitted again"; exit 1; }
wait_job "$(job_of collect_job <<< "$sub")"

echo "== srun -n 2 pldm_train: data-parallel training under Slurm equals the same two ranks on the loopback"
ddp=(--config "$here/../data/tiny_train.yaml" --max-steps 20)
port=$((29400 + $$ % 500))
for r in 1 0; do
  WORLD_SIZE=2 RANK=$r MASTER_ADDR=127.0.0.1 MASTER_PORT=$port \
      "$bin/pldm_train" "${ddp[@]}" --output "$out/ddp_loopback" > "$out/ddp_loopback.rank$r.log" 2>&1 &
done
wait
srun -n 2 --cpus-per-task 1 --time 0:05:00 "$bin/pldm_train" "${ddp[@]}" --output "$out/ddp_srun" \
    > "$out/ddp_srun.log" 2>&1 || { cat "$out/ddp_srun.log"; echo "srun -n 2 pldm_train failed"; exit 1; }
grep -q "data-parallel: rank 0 of 2 (local rank 0, slurm variables)" "$out/ddp_srun.log" \
    || { cat "$out/ddp_srun.log"; echo "pldm_train did not read srun's variables"; exit 1; }
grep -q "data-parallel: rank 1 of 2 (local rank 1, slurm variables)" "$out/ddp_srun.log" || exit 1
# The checkpoint's metadata holds the checksum of every model weight (FNV-1a over the bytes) and the step.
weights() {
  python3 - "$1" <<'PY'
import re, sys, zipfile
z = zipfile.ZipFile(sys.argv[1])
found = [m for n in z.namelist() for m in re.findall(rb'"(?:step|weights_checksum)":"?([0-9]+)', z.read(n))]
assert len(found) == 2, found
print(b" ".join(sorted(found)).decode())
PY
}
a="$(weights "$out/ddp_loopback/checkpoint.pt")"
b="$(weights "$out/ddp_srun/checkpoint.pt")"
[ -n "$a" ] && [ "$a" = "$b" ] || { echo "the srun weights ($b) differ from the loopback run's ($a)"; exit 1; }
echo "srun data-parallel ok: the same weights as on the loopback ($a)"

python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
def outcomes(d):
    """Per run: the success rate and every episode's closest approach (the tiny models rarely succeed)."""
    r = json.load(open(f"{out}/{d}/results.json"))
    assert r["complete"], (d, r["runs"])
    got = {}
    for p in r["points"]:
        for run in p["runs"]:
            e = json.load(open(f"{run['dir']}/eval.json"))
            got[(p["label"], run["seed"])] = (run["success_rate"], [x["min_distance"] for x in e["episode_results"]])
    return got
local, slurm, cancel = outcomes("local"), outcomes("slurm"), outcomes("cancel")
assert len(local) == 4 and len({str(v) for v in local.values()}) == 4, ("four different runs", local)
assert slurm == local, ("the array's results differ from the local run's", slurm, local)
assert cancel == local, ("the resubmitted sweep's results differ", cancel, local)
print("slurm sweep ok:", slurm)
PY
