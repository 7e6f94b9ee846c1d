# @package _global_
# Streamed training at a CPU's size, which the training bench times (python -m wakeml bench
# sections=[training]): the fast preset on a 480 m scene imaged at 113 px, one incidence
# (20 deg) and wind (3 m/s), 1,200 steps of batch 32 (38,400 fresh scenes), validation every
# 200 steps on 8 batches, test on 16 batches of every variant. Too short to learn the task
# (it ended at 9-23 %): the CPU protocol that learns is experiment=table3_cpu.
defaults:
  - override /data: stream
name: stream_cpu_${data.variant}
sim:
  fidelity: fast
  compile: true      # an hour of streaming: seconds of compilation once pay for themselves
  scene_size_m: 480.0
  grid_size: 160
  output_size: 113
data:
  variant: denoised
  batch_size: 32
  incidences: [20.0]
  wind_speeds: [3.0]
  test_variants: [noise_free, noisy, denoised]
model:             # Table 2's rates are for batch 256 over 50 epochs; these suit the short run
  learning_rate: 3.0e-3
  momentum: 0.9
  weight_decay: 1.0e-4
trainer:
  max_epochs: -1
  max_steps: 1200
  val_check_interval: 200
  limit_val_batches: 8
  limit_test_batches: 16
