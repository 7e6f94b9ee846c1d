# python -m wakeml export [overrides]: a stored copy of the grid, images per scene and variant.
defaults:
  - data: synthwake
  - sim: sar
  - _self_

out: export            # the folder
export:
  limit: null          # only the first N scenes (in grid order) of the data config
  variants: [noise_free, noisy, denoised]
  batch_size: 8        # scenes simulated together
device: cpu
