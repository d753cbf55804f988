#!/usr/bin/env bash
# run_trials over a Slurm job array: array task K of N runs shard K/N; a merge job after the array writes the run.
#
#   source .ws/devel/setup.bash     # the tasks get this shell's environment (sbatch --export=ALL, the default)
#   tools/slurm_trials.sh N OUT --world worlds/scene1.yaml --trials 100 --seed 1 [--jobs 2 --rate 3 ...]
#
# submits `sbatch --array=1-N` of this script, task K running
#   run_trials --shard K/N --out OUT/shard_K --resume ARGS...     (--resume: a requeued task continues its shard)
# and, once every task has ended (afterany: a shard with a failed trial exits 1, a shard stopped by its time limit
# keeps its results), `run_trials --merge OUT/shard_* --out OUT/merged` (seeds of a shard that never ran are named
# as missing). OUT must be on a file system every node sees. Extra sbatch options for both jobs:
# SBATCH_ARGS="--time=12:00:00 --partition=p". The command is RUN_TRIALS (default `rosrun alandr run_trials`).
# docs/trials.md#many-machines-shards-and-merge
#SBATCH --job-name=alandr_trials
#SBATCH --cpus-per-task=2
set -euo pipefail
run_trials="${RUN_TRIALS:-rosrun alandr run_trials}"

if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  usage="usage: slurm_trials.sh N OUT RUN_TRIALS_ARGS..."
  n="${1:?${usage}}"
  out="${2:?${usage}}"
  shift 2
  mkdir -p "${out}"
  out="$(realpath "${out}")"
  # shellcheck disable=SC2086  # SBATCH_ARGS: several options
  array="$(sbatch --parsable --array="1-${n}" ${SBATCH_ARGS:-} --output="${out}/slurm-%A_%a.out" "$0" "${out}" "$@")"
  array="${array%%;*}"
  # shellcheck disable=SC2086
  merge="$(sbatch --parsable --dependency="afterany:${array}" --job-name=alandr_trials_merge --cpus-per-task=1 \
    ${SBATCH_ARGS:-} --output="${out}/slurm-%j_merge.out" \
    --wrap "${run_trials} --merge $(printf '%q' "${out}")/shard_* --out $(printf '%q' "${out}/merged")")"
  echo "slurm_trials: array job ${array} (${n} shards), merge job ${merge}: ${out}/merged"
  exit 0
fi

out="$1"
shift
k="${SLURM_ARRAY_TASK_ID}"
n="${SLURM_ARRAY_TASK_COUNT}"
# shellcheck disable=SC2086  # RUN_TRIALS: a command and its arguments
exec ${run_trials} --shard "${k}/${n}" --out "${out}/shard_${k}" --resume "$@"
