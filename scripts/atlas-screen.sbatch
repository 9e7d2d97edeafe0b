#!/bin/bash
# One shard of an exolink atlas screen per Slurm array task.
#
#   sbatch --array=1-16 scripts/atlas-screen.sbatch                    # 16 shards, 1 CPU each
#   sbatch --array=1-16 --cpus-per-task=4 scripts/atlas-screen.sbatch  # 4 threads each
#   sbatch --array=1-16 --export=ALL,SCREEN_ARGS="--study my.exoproj --links 8" scripts/atlas-screen.sbatch
#   exolink atlas merge screen/shard-* --out screen/all                # once every task has ended
#
# What a user sets (all optional):
#   EXOLINK      the exolink binary; default `exolink` on PATH (`cargo install --path .`
#                puts it in ~/.cargo/bin). Every node must be able to run it.
#   SCREEN_ARGS  the screen's options; every task must get the same (the merge refuses
#                folders of different screens).
#   SCREEN_DIR   where the shard folders go; default `screen` in the folder sbatch was run
#                from (on a filesystem every node shares).
#   --cpus-per-task (on the sbatch line) the threads each task uses; default 1.
#   --array must be 1-N: task K of N runs shard K/N into SCREEN_DIR/shard-K.
# A task that was killed, timed out or requeued resumes its shard when it runs again.
# Slurm's log of each task is slurm-exolink-JOB_TASK.out in the folder sbatch was run from:
# Slurm opens it before this script runs, so it cannot go in a folder the script makes.
#SBATCH --job-name=exolink-screen
#SBATCH --time=04:00:00
#SBATCH --output=slurm-exolink-%A_%a.out
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?submit with sbatch --array=1-N}"
: "${SLURM_ARRAY_TASK_COUNT:=${SLURM_ARRAY_TASK_MAX}}"
exe="${EXOLINK:-exolink}"
if ! command -v "$exe" >/dev/null; then
    echo "atlas-screen.sbatch: \`$exe\` not found on $(hostname): set EXOLINK=/path/to/exolink (sbatch --export=ALL,EXOLINK=…) or put exolink on PATH (cargo install --path .)" >&2
    exit 2
fi
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
dir="${SCREEN_DIR:-screen}"
out="$dir/shard-${SLURM_ARRAY_TASK_ID}"
mkdir -p "$dir"
if [ -f "$out/screen.json" ]; then
    # A rerun (requeued, resubmitted): the folder knows its screen and shard; Slurm's
    # view of the array (its task count) may have changed since the first run.
    exec "$exe" atlas screen --quiet --out "$out"
fi
if [ "${SLURM_ARRAY_TASK_MIN:-1}" != 1 ]; then
    echo "atlas-screen.sbatch: submit with --array=1-N (the tasks start at ${SLURM_ARRAY_TASK_MIN})" >&2
    exit 2
fi
# shellcheck disable=SC2086 # SCREEN_ARGS is a list of options
exec "$exe" atlas screen ${SCREEN_ARGS:-} --quiet \
    --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" --out "$out"
