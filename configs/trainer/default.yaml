# Lightning Trainer arguments.
accelerator: auto
devices: 1
max_epochs: 50
max_steps: -1
val_check_interval: 108      # the seed's validation frequency, in training iterations
limit_val_batches: null
limit_test_batches: null
log_every_n_steps: 10
enable_progress_bar: true
