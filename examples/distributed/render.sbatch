#!/bin/bash
# A Slurm job array that renders one frame in 32 parts, one part per array task.
#
#   jobid=$(sbatch --parsable examples/distributed/render.sbatch scene.scene)
#   sbatch --dependency=afterok:"$jobid" --wrap 'rayq merge parts/part*.exr -o frame.png'
#
# Every task must see the same rayq version and the same scene file (a shared file system).
# Exit 1 means the scene has errors: every task fails the same way, so fix the scene. Exit 2 is
# usage or I/O (a full disk, an unreachable path): requeue the task, e.g.
#   scontrol requeue "${jobid}_7"
#SBATCH --job-name=rayq-frame
#SBATCH --array=0-31
#SBATCH --cpus-per-task=8
#SBATCH --output=logs/part-%a.out
set -euo pipefail
scene=${1:?usage: sbatch render.sbatch SCENE}
mkdir -p parts
exec rayq render "$scene" \
  --tile "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" \
  --threads "$SLURM_CPUS_PER_TASK" \
  --quiet \
  -o "parts/part$SLURM_ARRAY_TASK_ID.exr"
