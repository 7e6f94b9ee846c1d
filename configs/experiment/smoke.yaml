# @package _global_
# About a minute on two CPU cores: a streamed fast-preset run on two ships, to see everything work.
defaults:
  - override /data: stream
name: smoke
sim:
  fidelity: fast
data:
  batch_size: 8
  ships: [hsc_ii, tanker_i]
  incidences: [20.0]
  wind_speeds: [3.0]
  limit: null
  test_variants: [denoised, noisy]
model:
  classes: 10
trainer:
  max_epochs: -1
  max_steps: 20
  val_check_interval: 10
  limit_val_batches: 2
  limit_test_batches: 2
  log_every_n_steps: 5
