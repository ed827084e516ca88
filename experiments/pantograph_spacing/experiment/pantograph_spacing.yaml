# @package _global_
# Two benchmark pantographs on the benchmark catenary: the trailing one rides on the waves
# of the leading one. catstudy report experiment=pantograph_spacing -> reports/pantograph_spacing/
defaults:
  - override /model: FE
  - override /catenary: benchmark_2015
  - override /pantograph: benchmark_3mass
experiment_name: pantograph_spacing
catenary:
  n_spans: 18                     # 990 m: the window (spans 9-10, 440-550 m) lies ahead of every start position
simulation:
  window_spans: [8, 10]
  pantograph_positions_m: [200.0, 0.0]
speeds_kmh: [250, 270, 290, 300, 320]
grid:
  simulation:
    # [0.0]: one pantograph alone, the reference; then spacings 50-400 m by 25 m
    # (TSI ENE Table 4.2.13 asks for 200 m at >= 250 km/h, unverified)
    pantograph_positions_m: [[0.0], [50.0, 0.0], [75.0, 0.0], [100.0, 0.0], [125.0, 0.0], [150.0, 0.0],
                             [175.0, 0.0], [200.0, 0.0], [225.0, 0.0], [250.0, 0.0], [275.0, 0.0], [300.0, 0.0],
                             [325.0, 0.0], [350.0, 0.0], [375.0, 0.0], [400.0, 0.0]]
parallel:
  n_jobs: -1
report:
  kind: pantograph_spacing
  out_dir: reports/pantograph_spacing
  spacing:
    fine_scan: {speed_kmh: 300, from_m: 50, to_m: 400, step_m: 5}   # the whole range in 5 m steps
