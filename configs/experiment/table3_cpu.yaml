# @package _global_
# The seed's Table 3 on two CPU cores (scripts/table3_cpu.sh): every network trained on the same
# stored part of the seed's grid, exported once by the script: the 15,360 scenes at 20 deg
# incidence (both winds, all ships, speeds, headings and wind directions; the grid's own splits,
# 9,216 / 3,072 / 3,072), a 480 m scene imaged at 113 px (4.25 m pixels, the seed's 227 px over
# 960 m), the standard preset on a 256-point grid (1.9 m cells). The seed's AlexNet from
# scratch with SGDM (Table 2's family), validated every epoch; 25 minutes of training a
# network. The network is chosen by data.variant.
defaults:
  - override /data: stored
name: table3_cpu_${data.variant}
data:
  root: outputs/table3_cpu/data
  variant: denoised
  batch_size: 32
model:
  net: alexnet_seed
  learning_rate: 5.0e-3
  momentum: 0.9
  weight_decay: 5.0e-4
trainer:
  max_epochs: 20
  max_time: "00:00:25:00"   # the protocol's budget of training time a network (the cap: 30 minutes)
  val_check_interval: 1.0   # once an epoch
