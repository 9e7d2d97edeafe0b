#!/bin/bash
# One shard of an exolink atlas screen per Slurm array task.
#
#   sbatch --array=1-16 scripts/atlas-screen.sbatch            # 16 shards
#   sbatch --array=1-16 --export=ALL,SCREEN_ARGS="--study my.exoproj --links 8" scripts/atlas-screen.sbatch
#   exolink atlas merge screen/shard-* --out screen/all        # once every task has ended
#
# Each task writes screen/shard-K (K = the task id); a task that was killed or timed out
# is resumed by submitting the same array index again. Every task must get the same
# SCREEN_ARGS: the merge refuses folders of different screens.
#SBATCH --job-name=exolink-screen
#SBATCH --cpus-per-task=4
#SBATCH --time=04:00:00
#SBATCH --output=screen/slurm-%A_%a.out
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?submit with sbatch --array=1-N}"
: "${SLURM_ARRAY_TASK_COUNT:=${SLURM_ARRAY_TASK_MAX}}"
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
mkdir -p screen
# shellcheck disable=SC2086 # SCREEN_ARGS is a list of options
exec "${EXOLINK:-exolink}" atlas screen ${SCREEN_ARGS:-} --quiet \
    --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" \
    --out "screen/shard-${SLURM_ARRAY_TASK_ID}"
