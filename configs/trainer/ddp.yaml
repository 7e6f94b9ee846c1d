# Lightning's DDP: one process per device, on one machine or many. On CPUs it uses gloo.
# A stream is sharded per rank (each rank simulates different scenes); validation and test
# batches are split over the ranks and their metrics gathered.
# Many machines: run the same command on each with MASTER_ADDR, MASTER_PORT, NODE_RANK and
# WORLD_SIZE set (or under SLURM or torchrun, which Lightning detects), trainer.num_nodes=N.
defaults:
  - default
strategy: ddp
devices: 2
num_nodes: 1
