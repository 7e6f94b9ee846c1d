# python -m wakeml bench [overrides]: simulator cost per preset against the FFT floor.
defaults:
  - scene: default
  - sim: sar
  - _self_

presets: [fast, standard, reference]
repeats: 15
threads: 1
out_dir: benchmarks/results
