# The paper's grid: train on its train split (data=synthwake).
source: synthwake
variant: denoised          # noise_free | noisy | denoised
test_variants: [noise_free, noisy, denoised]
batch_size: 32
num_workers: 0
seed: 0                    # the grid's scene seeds
split_seed: 0              # its 60/20/20 split
ships: null                # a list of scene.ship keys; null: all ten
incidences: null           # e.g. [20.0]; null: 20, 32.5, 45
wind_speeds: null          # e.g. [3.0]; null: 3, 6
limit: null                # the first N scenes of the selection, in grid order
stream:
  scenes_per_wake: 4       # train batches hold runs of 4 scenes sharing a wake
sim_device: cpu            # cpu: simulate in the loader's workers; cuda: in the main process
