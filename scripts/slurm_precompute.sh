#!/usr/bin/env bash
# Precompute one motion's stance library on a Slurm cluster: an array job of N shards
# (`stancekit precompute --shard K/N`, K = SLURM_ARRAY_TASK_ID), then a merge that depends on it
# and writes the same bytes as a single-process run.
#
#   scripts/slurm_precompute.sh submit MOTION N OUT.mcap [SHARD_DIR]
#
# submits both jobs (sbatch), which run this script again as
#
#   sbatch --array=0-<N-1> slurm_precompute.sh shard MOTION N SHARD_DIR
#   sbatch --dependency=afterok:<array> slurm_precompute.sh merge SHARD_DIR N OUT.mcap
#
# SHARD_DIR (default OUT.shards) must be on a file system every node sees. STANCEKIT names the
# stancekit program (default: stancekit on PATH). Each shard uses SLURM_CPUS_PER_TASK threads.
#SBATCH --job-name=stancekit-precompute
#SBATCH --cpus-per-task=1
#SBATCH --output=stancekit-precompute-%A_%a.log
set -euo pipefail

stancekit=${STANCEKIT:-stancekit}
usage() {
  sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//' >&2
}

case "${1:-}" in
  shard)
    [ $# -eq 4 ] || { usage; exit 2; }
    motion=$2 n=$3 dir=$4
    k=${SLURM_ARRAY_TASK_ID:?"not set: run as an array task (sbatch --array=0-$((n - 1)))"}
    if [ -n "${SLURM_ARRAY_TASK_COUNT:-}" ] && [ "$SLURM_ARRAY_TASK_COUNT" != "$n" ]; then
      echo "slurm_precompute.sh: the array has $SLURM_ARRAY_TASK_COUNT tasks, not N = $n" >&2
      exit 2
    fi
    mkdir -p "$dir"
    RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1} \
      "$stancekit" precompute "$motion" --shard "$k/$n" --quiet -o "$dir/shard_$k.mcap"
    ;;
  merge)
    [ $# -eq 4 ] || { usage; exit 2; }
    dir=$2 n=$3 out=$4
    parts=()
    for ((k = 0; k < n; k++)); do
      parts+=("$dir/shard_$k.mcap")
    done
    "$stancekit" merge "${parts[@]}" -o "$out"
    ;;
  submit)
    [ $# -eq 4 ] || [ $# -eq 5 ] || { usage; exit 2; }
    motion=$2 n=$3 out=$4
    dir=${5:-${out%.mcap}.shards}
    script=$(realpath "$0")
    array=$(sbatch --parsable --array=0-$((n - 1)) "$script" shard "$motion" "$n" "$dir")
    array=${array%%;*}
    merge=$(sbatch --parsable --dependency=afterok:"$array" "$script" merge "$dir" "$n" "$out")
    echo "submitted: shards in job $array, merge in job ${merge%%;*} (writes $out)"
    ;;
  *)
    usage
    exit 2
    ;;
esac
