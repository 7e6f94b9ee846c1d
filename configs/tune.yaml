# python -m wakeml tune [experiment=NAME] [fit overrides] [tune.KEY=VALUE]
# Each trial is a fit composed from fit.yaml with the same overrides and the trial's values.
defaults:
  - fit
  - tune: table2
  - _self_
