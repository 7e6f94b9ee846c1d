#!/usr/bin/env bash
# The seed's Table 3 on two CPU cores (configs/experiment/table3_cpu.yaml): export the 15,360
# scenes at 20 deg once (about 9 minutes; a second run skips what is on disk), train the I-Net,
# I_n-Net and I_d-Net on them (25 minutes each), then evaluate every network on the train
# and test sets of every variant, beside the seed's figures.
# Usage: bash scripts/table3_cpu.sh [extra fit overrides]
set -euo pipefail
python=${PYTHON:-.venv/bin/python}
root=outputs/table3_cpu/data
"$python" -m wakeml export out="$root" data.incidences=[20.0] sim.scene_size_m=480.0 sim.grid_size=256 \
  sim.output_size=113 sim.compile=true export.batch_size=16
for variant in noise_free noisy denoised; do
  "$python" -m wakeml fit experiment=table3_cpu data.root="$root" data.variant="$variant" \
    trainer.enable_progress_bar=false "$@"
done
runs=()
for variant in noise_free noisy denoised; do
  runs+=("evaluate.networks.$variant=$(cat "outputs/table3_cpu_$variant/mlflow_run_id")")
done
"$python" -m wakeml evaluate data=stored data.root="$root" "${runs[@]}" evaluate.out=outputs/table3_cpu/evaluation
# The committed results: the tables, the curves, the confusion matrices of each network on its own
# variant and the sample grid.
ev=outputs/table3_cpu/evaluation
cp "$ev/table3.md" benchmarks/results/table3_cpu.md
cp "$ev/table3.csv" benchmarks/results/table3_cpu.csv
cp "$ev/curves.png" benchmarks/results/table3_cpu_curves.png
for variant in noise_free noisy denoised; do
  cp "$ev/confusion_${variant}_on_${variant}.png" "docs/images/table3_cpu_confusion_$variant.png"
done
cp "$ev/sample_grid.png" docs/images/table3_cpu_sample_grid.png
printf '\nThe whole script (export skipped where done, three fits, evaluate): %d min, bash scripts/table3_cpu.sh, %s.\n' \
  $((SECONDS / 60)) "$(date -u +%F)" >> benchmarks/results/table3_cpu.md
