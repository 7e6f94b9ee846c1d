# @package _global_
# The seed's protocol for the I_d-Net: the grid's denoised variant, batch 256, 50 epochs,
# validation every 108 iterations, SGDM with Table 2's optimum for I_d. Meant for a GPU.
defaults:
  - override /data: synthwake
sim:
  compile: true      # a long run: seconds of compilation once, then the fused kernels
name: denoised
data:
  variant: denoised
  batch_size: 256
model:
  net: alexnet_seed  # the seed's own AlexNet (MATLAB's layer list)
  learning_rate: 2.5684e-3
  momentum: 0.93352
  weight_decay: 7.8834e-5
trainer:
  max_epochs: 50
  val_check_interval: 108
