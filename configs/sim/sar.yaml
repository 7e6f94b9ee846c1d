# The built-in SAR simulator. Every key is documented in wakeml/simulator/config.py.
# These are the code's defaults, listed for reading (tests/simulator/test_config.py holds them equal);
# each component's parameters are its class's defaults (wakeml/physics).
name: sar
fidelity: standard        # fast | standard | reference (see README: fidelity presets)
platform: terrasar_x      # terrasar_x | sentinel1_iw | cosmo_skymed | iceye: fills the radar's nulls below
grid_size: null           # internal grid points per side; null takes the preset's
precision: null           # float32 | float64; null takes the preset's
facet_table: null         # nodes per axis of the facet NRCS table over each scene's slopes; 0: every pixel; null: the preset's
scene_size_m: 960.0
output_size: 227
fetch_m: 20000.0
spectrum: jonswap         # jonswap | pierson_moskowitz | elfouhaily
spreading: cos2s          # cos2s | mitsuyasu
speckle: k                # k | gamma
denoiser: median          # median | lee | frost
bragg_spectrum: elfouhaily  # the Bragg waves' spectrum: jonswap | pierson_moskowitz | elfouhaily; null: as spectrum
bragg_spreading: elfouhaily # the Bragg waves' spreading: cos2s | mitsuyasu | elfouhaily; null: as spreading
cache_size: 64
noise_grid: native        # native: speckle and denoiser on the 3.3 m cells' grid, then resize (the seed's); output
sea_draws: grid          # grid: quickest; wavenumber: the same sea on every grid size (compare presets)
compile: false            # true: torch.compile fuses the per-pixel work (seconds once per process, then faster)
native: true              # velocity bunching, the resize, the speckle's uniforms and (float32 scenes) the speckle and the facet table's reads by C kernels where a C compiler built them (wakeml/native); false: torch
reuse_memory: true        # keep freed memory for reuse (glibc, process-wide): no page faults for each new temporary
ship_echo: false          # the ship's own echo, shifted in azimuth by its line-of-sight speed (off in the seed)
turbulent_wake: false     # Bragg waves damped in a widening band behind the hull (off in the seed)
components:               # by kind (spectra, spreading, speckle, denoisers), then by name
  elfouhaily: {}
  jonswap: {gamma: 3.3, peak_law: textbook, clamp_to_fully_developed: false}
  pierson_moskowitz: {}
  cos2s: {s: 8.0}
  mitsuyasu: {}
  gamma: {looks: null}       # null: the sensor's looks per output pixel
  k: {looks: null, nu: 10.0}
  frost: {size: 7, damping: 2.0, border: reflect}
  lee: {size: 7, border: reflect}
  median: {size: 5, border: reflect, native: true}   # native: the C kernel where a C compiler built it (wakeml/native)
radar:                    # null: the platform's value (wakeml/simulator/platforms.py)
  frequency_hz: null
  polarisation: null        # HH | VV
  altitude_m: null
  platform_velocity: null
  resolution_az_m: null     # ground resolution, FWHM [m]
  resolution_rg_m: null
  looks: null               # the product's looks before resampling (its ENL)
  nesz_db: null             # noise-equivalent sigma zero [dB]
  thermal_noise: true       # add that noise to the noisy variants
  unresolved_tilt: false    # tilt facets by the waves between the grid and k_B / tilt_cutoff_ratio too
  tilt_cutoff_ratio: 3.0
  breaking_zones: true      # add the non-Bragg return of breaking zones (Kudryavtsev et al. 2003)
  permittivity_real: 49.0
  permittivity_imag: 35.5
  min_local_incidence_deg: 15.0
  hydrodynamic_modulation: true
  relaxation_rate: 0.5
  velocity_bunching: true
  range_to_velocity_s: null
  bunching_margin_m: 120.0  # azimuth margin each side over which velocity bunching runs
wake:
  solver: null              # fft | integral; null takes the preset's
  hull_form: wigley         # wigley | wall_sided
  fft_pad: 4
  fft_damping_bins: 0.5
  fft_compensate_damping: true
  integral_oversampling: 2.0
  integral_damping: 0.0
  cache_size: 32
  rotate: null              # solve once per ship and speed at heading 0, turn to each heading; null: fft only
  ship_frame_cache_size: 64
  heading_cache_size: 16    # sampling matrices of the rotation kept, one per heading (any ship)
  breaking: false           # cap the wake's waves at breaking_steepness (off in the seed)
  breaking_steepness: 0.44  # ak; 0.44: the Stokes wave of greatest height
  echo_rcs_dbsm: null       # the ship echo's RCS [dB m^2]; null: Skolnik's fit to displacement and frequency
  turbulent_damping: 0.5    # fraction of the Bragg spectrum removed on the track at the stern
  turbulent_relaxation_m: 10000.0  # the damping relaxes by 1/e over this distance behind the stern
  turbulent_width_exponent: 0.2    # the band's width B (1 + s/B)^p at s behind the stern
