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
