# @package _global_
# The seed's protocol for the I_n-Net: the grid's noisy variant, batch 256, 50 epochs,
# validation every 108 iterations, SGDM with Table 2's optimum for I_n. Meant for a GPU.
defaults:
  - override /data: synthwake
sim:
  compile: true      # a long run: seconds of compilation once, then the fused kernels
name: noisy
data:
  variant: noisy
  batch_size: 256
model:
  net: alexnet_seed  # the seed's own AlexNet (MATLAB's layer list)
  learning_rate: 1.0122e-3
  momentum: 0.97300
  weight_decay: 2.0062e-10
trainer:
  max_epochs: 50
  val_check_interval: 108
