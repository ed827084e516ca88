# @package _global_
# Pantograph design search: NSWC sweeps over the operating range, minimise the worst
# sigma/Fm (EN 50367 criterion) with no contact loss. Bounds are physical ranges [SI].
experiment_name: optimize
speeds_kmh: [150, 160, 170, 180, 190, 200, 210, 220, 230, 240, 250, 260, 270, 280, 290, 300]
optimize:
  target: pantograph
  n_trials: 20
  n_jobs: 2             # trials in threads (the kernel releases the GIL)
  storage: null         # default: SQLite file optuna.db in store.path
  study_name: pantograph_nswc
  seed: 0
  model: NSWC
  objectives: [worst_cv]    # worst_cv | f_max | f_p2p | worst_stat_max; two or more -> NSGA-II
  constraints: [no_loss]    # no_loss | f_min_positive
  pruning: true
  bounds:
    m1: {low: 4.0, high: 12.0}          # [kg]
    c1: {low: 20.0, high: 400.0, log: true}   # [N s/m]
    k1: {low: 5000.0, high: 100000.0, log: true}  # [N/m]
    m2: {low: 4.0, high: 20.0}          # [kg]
    c2: {low: 5.0, high: 200.0, log: true}    # [N s/m]
    k2: {low: 0.0, high: 0.0}           # [N/m] low == high: fixed, not searched
    F2: {low: 54.0, high: 54.0}         # [N] fixed static uplift (widen to search it)
