#!/usr/bin/env bash
# The reduced CPU protocol end to end: I-Net, I_n-Net and I_d-Net, then Table 3 across them.
# Usage: bash scripts/paper_cpu.sh [extra fit overrides]   (about 50 minutes on 2 cores)
set -euo pipefail
python=${PYTHON:-.venv/bin/python}
for variant in noise_free noisy denoised; do
  "$python" -m wakeml fit experiment=paper_cpu data.variant="$variant" trainer.enable_progress_bar=false "$@"
done
runs=()
for variant in noise_free noisy denoised; do
  runs+=("evaluate.networks.$variant=$(cat "outputs/paper_cpu_$variant/mlflow_run_id")")
done
"$python" -m wakeml evaluate "${runs[@]}" sim.fidelity=fast sim.scene_size_m=480.0 sim.grid_size=160 \
  sim.output_size=113 data.incidences=[20.0] data.wind_speeds=[3.0] data.batch_size=32 \
  evaluate.limit_batches=16 evaluate.out=outputs/paper_cpu_evaluation
