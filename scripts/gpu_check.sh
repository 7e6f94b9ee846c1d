#!/usr/bin/env bash
# On a CUDA machine: scenes per second in batches of 64 and 256 (standard preset), every layer on
# the card against the CPU, the seed's AlexNet training images per second in memory and streamed
# (simulated on the card), and the expected wall time of scripts/table3_gpu.sh; writes benchmarks/results/gpu_check.md
# naming the card (wakeml/bench/gpu.py). Arguments go to python -m wakeml.bench.gpu.
set -euo pipefail
cd "$(dirname "$0")/.."
python=${PYTHON:-.venv/bin/python}
if [ ! -x "$python" ]; then
    bash scripts/setup.sh
fi
exec "$python" -m wakeml.bench.gpu "$@"
