#!/usr/bin/env bash
# The fish (or any config) as a sharded Slurm job (README "Sharding a job"):
# `scales prepare` as one job, `scales grow` as an array of N tasks (task I
# grows shard I/N, I = 0..N-1) that starts once prepare succeeded, and
# `scales merge` once every task succeeded (--dependency=afterok). The job
# files go to WORK, which every node must see (a shared filesystem).
#
#   bash configs/slurm_fish.sh [N [CONFIG [OUT]]]      N = 16, configs/fish.yaml, WORK/fish.ply
#
# Environment: SCALES (the scales binary, default `scales` on PATH), WORK
# (default ./scales-job), THREADS per task (default 4), PARTITION (default:
# the cluster's), WAIT=1 to return only when merge has ended (with its exit
# status). Prints the three job ids.
set -euo pipefail
shards=${1:-16}
config=$(realpath "${2:-$(dirname "$0")/fish.yaml}")
work=$(realpath -m "${WORK:-scales-job}")
out=$(realpath -m "${3:-$work/fish.ply}")
# Absolute: the jobs run in WORK (--chdir).
scales=$(command -v "${SCALES:-scales}" || true)
[ -n "$scales" ] || { echo "slurm_fish.sh: no scales binary (${SCALES:-scales}); set SCALES" >&2; exit 66; }
scales=$(realpath "$scales")
threads=${THREADS:-4}
mkdir -p "$work"

common=(--parsable --cpus-per-task="$threads" --chdir="$work")
[ -n "${PARTITION:-}" ] && common+=(--partition="$PARTITION")
# A path as one word of --wrap's /bin/sh: single-quoted, each ' as '\''.
q() { printf "'%s'" "$(printf '%s' "$1" | sed "s/'/'\\\\''/g")"; }

prepare=$(sbatch "${common[@]}" --job-name=scales-prepare --output="$work/prepare.out" \
  --wrap "$(q "$scales") prepare $(q "$config") -o $(q "$work/job.ckpt") --threads $threads --report $(q "$work/prepare.json")")
# ALF_PROGRESS lines of each task go to its own grow-I.out.
# --kill-on-invalid-dep: when prepare (or a grow) fails, the jobs after it
# are cancelled instead of waiting for ever.
grow=$(sbatch "${common[@]}" --job-name=scales-grow --dependency=afterok:"$prepare" --kill-on-invalid-dep=yes \
  --array=0-$((shards - 1)) \
  --output="$work/grow-%a.out" \
  --wrap "$(q "$scales") grow $(q "$work/job.ckpt") --shard \${SLURM_ARRAY_TASK_ID}/$shards -o $(q "$work")/part_\${SLURM_ARRAY_TASK_ID}.bin --threads $threads --report $(q "$work")/grow_\${SLURM_ARRAY_TASK_ID}.json")
parts=""
for ((i = 0; i < shards; ++i)); do parts+=" $(q "$work/part_$i.bin")"; done
wait=()
[ "${WAIT:-0}" = 1 ] && wait=(--wait)
echo "prepare $prepare, grow $grow (array 0-$((shards - 1))), merge:"
sbatch "${common[@]}" "${wait[@]}" --job-name=scales-merge --dependency=afterok:"$grow" --kill-on-invalid-dep=yes \
  --output="$work/merge.out" \
  --wrap "$(q "$scales") merge $(q "$work/job.ckpt")$parts -o $(q "$out") --threads $threads --report $(q "$work/merge.json")"
