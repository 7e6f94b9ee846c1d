# @package _global_
# The seed's protocol for the I-Net: the grid's noise_free variant, batch 256, 50 epochs,
# validation every 108 iterations, SGDM with Table 2's optimum for I. Meant for a GPU.
defaults:
  - override /data: synthwake
sim:
  compile: true      # a long run: seconds of compilation once, then the fused kernels
name: noise_free
data:
  variant: noise_free
  batch_size: 256
model:
  net: alexnet_seed  # the seed's own AlexNet (MATLAB's layer list)
  learning_rate: 2.1245e-3
  momentum: 0.89919
  weight_decay: 5.4902e-4
trainer:
  max_epochs: 50
  val_check_interval: 108
