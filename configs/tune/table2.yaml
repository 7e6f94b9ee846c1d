# Bayesian search over the seed's space (Table 2), with pruning on validation accuracy by step.
n_trials: 30            # the study's total: a rerun with more adds only the difference
sampler: gp             # gp: Gaussian process (as the seed); tpe: tree-structured Parzen, for many workers
seed: 0
worker: null            # seeds this process's sampler with (seed, worker); null: the process id
study_name: null        # null: <name>_tune
storage: null           # null: sqlite:///<absolute cwd>/optuna.db; any SQLAlchemy URL for many machines
space:                  # name -> the fit key it sets, its range and scale
  learning_rate: {key: model.learning_rate, low: 1.0e-5, high: 0.5, log: true}
  momentum: {key: model.momentum, low: 0.1, high: 0.98, log: false}
  l2: {key: model.weight_decay, low: 1.0e-10, high: 1.0e-2, log: true}
pruner:
  enabled: true         # median pruning on val/acc, reported at each validation's global step
  n_startup_trials: 5   # trials that always run to the end
  n_warmup_steps: 0     # steps before a trial can be pruned
test_trials: false      # also test each trial's best checkpoint (slower)
keep_checkpoints: false # keep each trial's checkpoints (about 0.5 GB a trial) and log its best
heartbeat_s: 60         # a trial silent this long (its process killed) is failed and retried
