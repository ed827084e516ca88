# @package _global_
# catstudy optimize experiment=calibrate_catenary [optimize.n_trials=N] [optimize.write_conf=true]
defaults:
  - override /optimize: calibration
