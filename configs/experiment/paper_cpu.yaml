# @package _global_
# A reduced protocol that a 2-core CPU finishes in under an hour: the fast preset, one
# incidence (20 deg) and wind (3 m/s), streamed training, 300 steps of batch 32, validation
# every 100 steps on 4 batches, test on 8 batches of every variant. Train the three
# networks with data.variant=noise_free|noisy|denoised (name=paper_cpu_<variant>).
defaults:
  - override /data: stream
name: paper_cpu
sim:
  fidelity: fast
data:
  variant: denoised
  batch_size: 32
  incidences: [20.0]
  wind_speeds: [3.0]
  test_variants: [noise_free, noisy, denoised]
trainer:
  max_epochs: -1
  max_steps: 300
  val_check_interval: 100
  limit_val_batches: 4
  limit_test_batches: 8
