#!/usr/bin/env bash
# The first call on a fresh GPU machine after the warp transfers (this session's plan): the solve profile and the
# step benchmark of the paper tank alone (timings), then the long physics runs side by side in the time left.
#   bash bench/gpu_first.sh TOTAL_S JOB [JOB ...]
set -u
start=$(date +%s)
total=$1; shift
export PYTHONPATH=${PYTHONPATH:-}:$PWD
mkdir -p /tmp/back
{
  timeout 150 python3 bench/profile_solve.py --case cases/wave_tank.toml --device cuda --steps 10 2>&1 | grep -v Warning
  timeout 100 python3 bench/bench_step.py --device cuda --case cases/wave_tank.toml --steps 30 --warmup 5 2>&1 | grep '^|'
} > /tmp/back/profile.txt
bash bench/gpu_parallel.sh $((total - $(date +%s) + start)) "$@"
