# python -m wakeml bench [overrides]: simulator cost per preset against the FFT floor, and the sections below.
# Every key is typed and range-checked before anything runs (wakeml/bench/settings.py, one class per section).
defaults:
  - scene: default
  - sim: sar
  - _self_

# sections: which to run, in this order: simulator (the default: cost per preset, wakes, denoisers, FFT floor;
# about 2-3 min) | gmf | wake_visibility |
# fidelity | stability | training | preset_accuracy | wake_options; all: every one (hours). Each says before it starts how
# long its last run took (durations.csv in out_dir).
sections: [simulator]
presets: [fast, standard, reference]   # simulator.md, simulator.csv, wake.csv; []: skip that section
repeats: 10
threads: 1
wakes: true         # also time the wake solvers and a scene with a cached wake
compiled: true      # also time each preset with sim.compile=true
denoisers: [median, lee, frost, bm3d]   # the denoise stage of each installed one
out_dir: benchmarks/results
data_bench:          # section training: streamed data against AlexNet training speed (training.md, data.csv; steps: 0 skips it)
  fidelity: standard
  batch_size: 16
  steps: 4
  workers: [0, 1, 2]
  threads: null      # training threads; null: torch's choice
  compile: true      # stream with sim.compile=true
training_bench:      # section training: training images/s per experiment, streamed and in memory (training.md)
  experiments: [smoke, stream_cpu]
  modes: [grid, continuous]   # data.stream.mode: the seed's values, or every parameter drawn from its range
  steps: 6
  workers: [0, 1]
  threads: null
stability:           # every corner of the ranges in float32 and float64 (stability.md)
  fidelity: fast
gmf:                 # the open sea's NRCS against empirical GMFs (gmf.md, .csv, .png)
  fidelity: standard
  winds: [3.0, 5.0, 7.0, 10.0, 15.0]
  directions: [0.0, 45.0, 90.0, 135.0, 180.0]   # look relative to the wind [deg]: 0 upwind, 90 crosswind
  incidences: [20.0, 25.0, 30.0, 35.0, 40.0, 45.0]
  seeds: 2
wake_visibility:     # the wake's signal-to-clutter ratio in image, noisy, denoised (wake_visibility.md)
  fidelity: fast
  scenes_per_ship: 12   # drawn from the seed's grid: 120 scenes
  near_m: 40.0          # the stretch of the wedge astern that is measured [m]
  far_m: 440.0
  seed: 0
fidelity:            # cost against error per preset and wake solver, the same seas (fidelity.md, .png)
  repeats: 5
  threads: [1, null]  # null: all of torch's threads
  gpu: true           # also time each configuration on the CUDA device, when there is one
preset_accuracy:     # the accuracy each preset's data gives a small network (preset_accuracy.md, .png)
  sim: {scene_size_m: 480.0, output_size: 64}   # over sim: a 480 m scene imaged at 64 px
  ships: [cargo_i, cargo_ii, tanker_i, tanker_ii, passenger_i, passenger_ii, hsc_i, hsc_ii, fishing_i, fishing_ii]
  speed_indices: [1, 4]          # into each ship's six Table 1 speeds
  headings: [60.0, 240.0]        # [deg]; 10 ships x 2 speeds x 2 headings = a bank of 40 wakes
  train_per_wake: 20             # 800 training scenes
  test_per_wake: 5               # 200 test scenes, on seas no training scene has
  wind_speeds: [3.0, 6.0]
  incidences: [20.0, 32.5, 45.0]
  layers: [image, denoised]      # one network per layer: image (noise-free) | noisy | denoised
  epochs: 12
  batch_size: 32
  learning_rate: 2.0e-3
  width: 16
  batch: 16
  seed: 0
  configurations: [[fast, fft], [standard, fft], [standard, integral], [reference, integral]]
wake_options:        # the accuracy protocol with each ship feature off and on alone (wake_options.md, wake_breaking.csv)
  sim: {fidelity: fast, scene_size_m: 960.0, output_size: 96}   # the seed's 960 m scene, imaged at 96 px
  options: [baseline, ship_echo, turbulent_wake, breaking]
  breaking_fidelity: standard    # the share of the seed's wakes breaking touches, at this preset
  breaking_steepness: 0.44
  breaking_headings: [0.0, 22.5, 45.0, 67.5, 90.0, 112.5, 135.0, 157.5, 180.0, 202.5, 225.0, 247.5, 270.0, 292.5, 315.0, 337.5]  # the seed's
  ships: [cargo_i, cargo_ii, tanker_i, tanker_ii, passenger_i, passenger_ii, hsc_i, hsc_ii, fishing_i, fishing_ii]
  speed_indices: [1, 4]
  headings: [60.0, 240.0]
  train_per_wake: 20
  test_per_wake: 5
  wind_speeds: [3.0, 6.0]
  incidences: [20.0, 32.5, 45.0]
  layers: [image, denoised]
  epochs: 12
  batch_size: 32
  learning_rate: 2.0e-3
  width: 16
  batch: 16
  seed: 0
