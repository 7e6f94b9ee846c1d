#!/usr/bin/env bash
# The seed's full protocol on a GPU: the whole grid (46,080 scenes, 960 m at 227 px, the standard
# preset) exported once on the GPU, then the I-Net, I_n-Net and I_d-Net trained on it as the seed
# did (configs/experiment/{noise_free,noisy,denoised}.yaml: the seed's AlexNet, batch 256,
# 50 epochs, validation every 108 iterations, Table 2's SGDM values), then Table 3.
# Each fit prints its projected wall time once its first steps are timed (measured on the
# machine it runs on); a stopped fit continues with the same command and ckpt_path=last.
# The export holds about 14 GB of PNGs; training one network decodes three variants into
# about 14 GB of memory.
# Usage: bash scripts/table3_gpu.sh [extra fit overrides]
set -euo pipefail
python=${PYTHON:-.venv/bin/python}
root=outputs/table3_gpu/data
"$python" -m wakeml export out="$root" device=cuda sim.compile=true export.batch_size=64
for variant in noise_free noisy denoised; do
  "$python" -m wakeml fit experiment="$variant" data=stored data.root="$root" trainer.enable_progress_bar=false "$@"
done
runs=()
for variant in noise_free noisy denoised; do
  runs+=("evaluate.networks.$variant=$(cat "outputs/$variant/mlflow_run_id")")
done
"$python" -m wakeml evaluate data=stored data.root="$root" data.batch_size=256 "${runs[@]}" \
  evaluate.out=outputs/table3_gpu/evaluation
