#!/usr/bin/env bash
# A moeps training as a Slurm batch job, resumable across jobs (a run longer than one job's time limit).
#   sbatch scripts/slurm_train.sh TASK SEED RUN_DIR        e.g.  sbatch scripts/slurm_train.sh beerpong 0 runs/bp-0
# Submit the same line again (or with --dependency=afterany:JOBID) to continue: when RUN_DIR holds a
# checkpoint the job resumes it. Slurm sends SIGTERM at the time limit (--signal below gives moeps 5 minutes
# before SIGKILL); moeps writes its checkpoint and exits with 130. The result does not depend on the number of
# ranks or threads, so later jobs may use other sizes.
#SBATCH --job-name=moeps-train
#SBATCH --ntasks=32
#SBATCH --cpus-per-task=2
#SBATCH --time=24:00:00
#SBATCH --signal=TERM@300
#SBATCH --output=moeps-train-%j.log
set -euo pipefail
task=${1:?usage: sbatch scripts/slurm_train.sh TASK SEED RUN_DIR}
seed=${2:?seed}
dir=${3:?run directory}
moeps=${MOEPS:-moeps}
threads=${SLURM_CPUS_PER_TASK:-1}
if [ -f "$dir/checkpoint.txt" ]; then
  args=(train --out "$dir" --resume --threads "$threads" --checkpoint-every 200)
else
  args=(train --task "$task" --seed "$seed" --out "$dir" --threads "$threads" --checkpoint-every 200)
fi
# srun starts the ranks (Slurm's MPI integration); with a plain mpirun use: mpirun -n "$SLURM_NTASKS" ...
# exec, so that Slurm's SIGTERM reaches rank 0, which checkpoints and releases the other ranks.
exec srun --kill-on-bad-exit=0 "$moeps" "${args[@]}" --quiet
