# @package _global_
# A tiny sweep for trying things out (2 models x 3 speeds, 6 spans).
experiment_name: smoke
models: [SSNC, NSWC]
speeds_kmh: [150, 250, 350]
simulation:
  spans: 6
  transient_spans: 3
