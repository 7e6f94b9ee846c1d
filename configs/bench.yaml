# python -m wakeml bench [overrides]: simulator cost per preset against the FFT floor.
defaults:
  - scene: default
  - sim: sar
  - _self_

presets: [fast, standard, reference]
repeats: 15
threads: 1
wakes: true         # also time the wake solvers and a scene with a cached wake
denoisers: [median, lee, frost, bm3d]   # the denoise stage of each installed one
out_dir: benchmarks/results
data_bench:          # streamed data against AlexNet training speed (steps: 0 skips it)
  fidelity: standard
  batch_size: 16
  steps: 4
  workers: [0, 1, 2]
  threads: null      # training threads; null: torch's choice
training_bench:      # training images/s per experiment, streamed and in memory (training.md)
  experiments: [smoke, paper_cpu]
  steps: 6
  workers: [0, 1]
  threads: null
stability:           # every corner of the ranges in float32 and float64 (stability.md)
  enabled: true
  fidelity: fast
fidelity:            # cost against error per preset and wake solver, the same seas (fidelity.md, .png)
  enabled: true
  repeats: 5
  threads: [1, null]  # null: all of torch's threads
