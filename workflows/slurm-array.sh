#!/usr/bin/env bash
# A foamexport sweep as a plain Slurm job array, for clusters without Snakemake.
#
#   foamexport sweep --count 100,200,400 --porosity 0.75,0.80 --seeds 1..10 -o DIR
#   sbatch --array=1-60 DIR/slurm-array.sh DIR      # one array task per job (60 = jobs in the plan)
#   JOBS_PER_TASK=10 sbatch --export=ALL,JOBS_PER_TASK --array=1-6 DIR/slurm-array.sh DIR   # 10 jobs per task
#   sbatch --dependency=afterok:<array job id> --wrap 'cd DIR && foamexport summarize runs -o summary'
#
# Task k runs the jobs (k-1)*JOBS_PER_TASK+1 … k*JOBS_PER_TASK, i.e. lines 2… of DIR/plan.tsv
# (line 1 is the header). A job whose report exists and records no failed check is skipped, so
# resubmitting the same array redoes only what is missing. Job output goes to logs/JOB.log in DIR.
# FOAMEXPORT=PATH overrides the binary recorded in the plan. The --array line below is only a
# placeholder: give the range on the command line, as above. Resources: a job of N = 800 takes
# about a second and some tens of MB; raise --time/--mem for large N or heavy formats (stl, step).
#SBATCH --job-name=foamexport-sweep
#SBATCH --array=1-1
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=00:30:00
set -euo pipefail

dir="${1:-${SLURM_SUBMIT_DIR:-.}}"
cd "$dir"
plan=plan.tsv
[ -f "$plan" ] || { echo "slurm-array: no $plan in $(pwd) (give the sweep directory as the argument)" >&2; exit 2; }
task="${SLURM_ARRAY_TASK_ID:?slurm-array: SLURM_ARRAY_TASK_ID is not set (submit with sbatch --array=1-JOBS)}"
per="${JOBS_PER_TASK:-1}"
case "$task$per" in *[!0-9]*) echo "slurm-array: task id and JOBS_PER_TASK must be integers" >&2; exit 2 ;; esac
total=$(($(wc -l < "$plan") - 1))
first=$(((task - 1) * per + 1))
last=$((task * per < total ? task * per : total))
[ "$first" -le "$total" ] || { echo "slurm-array: task $task is past the plan's $total jobs" >&2; exit 0; }
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
mkdir -p logs
failed=0
for ((job = first; job <= last; job++)); do
  # Columns: job id n porosity replicate seed dir report foamexport args (docs/sweeps.md).
  IFS=$'\t' read -r index id _n _porosity _replicate _seed jobdir report bin args \
    < <(sed -n "$((job + 1))p" "$plan")
  [ "$index" = "$job" ] || { echo "slurm-array: line $((job + 1)) of $plan is job '$index', expected $job" >&2; exit 2; }
  if [ -f "$report" ] && ! grep -q '"passed": false' "$report"; then
    echo "job $job ($id): done already, skipped"
    continue
  fi
  mkdir -p "$jobdir"
  # The plan's args column is shell-quoted by foamexport sweep (no tabs or newlines inside).
  eval "set -- $args"
  if "${FOAMEXPORT:-$bin}" "$@" 2> "logs/$id.log"; then
    echo "job $job ($id): done"
  else
    echo "job $job ($id): FAILED (exit $?), see $dir/logs/$id.log" >&2
    failed=1
  fi
done
exit "$failed"
