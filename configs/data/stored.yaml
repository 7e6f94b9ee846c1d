# A dataset that `python -m wakeml export out=DIR` wrote: train, validate and test from its files.
# Its export.json sets the grid's seeds, its selection (unless one is given here) and the simulator
# settings (so the image size); every variant used must have been exported.
source: stored
root: ???                  # the export's folder: data.root=DIR
variant: denoised          # noise_free | noisy | denoised
test_variants: [noise_free, noisy, denoised]
batch_size: 32
num_workers: 0             # the images are decoded into memory once; gathering a batch takes microseconds
ships: null                # null (all four): the export's own selection; or a part of it
incidences: null
wind_speeds: null
limit: null
