# python -m wakeml fit [experiment=NAME] [overrides]
defaults:
  - data: synthwake
  - sim: sar
  - model: alexnet
  - trainer: default
  - logger: mlflow
  - _self_
  - experiment: null    # last, so that an experiment overrides everything above

name: wakeml          # the run's name in MLflow and its folder under out_dir
out_dir: outputs      # checkpoints go to out_dir/name/checkpoints
ckpt_path: null       # "last" resumes out_dir/name/checkpoints/last.ckpt into the same MLflow run
checkpoint:
  every_minutes: 30   # also write last.ckpt after this much training time (validations and SIGTERM/Ctrl+C write it too)
seed: 0
best_params: null     # a tune study's best_params.yaml: its values override the composed config
keep_checkpoints: true  # false (as tune's trials): delete them after the fit and log none
test: true            # after fitting, test the best checkpoint on every data.test_variants
