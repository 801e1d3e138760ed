# Range-adaptive D_t in simulation (issue: range-adaptive D_t, the paper's future work): a
# parked car at 20, 40 or 60 m hidden for about 19 to 59 frames (scenarios/occlusion_range.yaml),
# seen through the labelled CasA profile (its localisation noise grows with range, fitted on
# KITTI train-minus-val: data/profiles/casa.yaml), tracked by RobMOT with D_t fitted on the same
# split as the paper's constant or by range, and by the oracle (true association, told the
# true noise). `robmot reproduce range_dt` runs this study and writes its tables into
# reports/range_adaptive_dt. The D_t values are `robmot calibrate --by-range` (and without)
# on CasA, train-minus-val, score >= alpha_conf = 0, gate 2 m: see that report's first table.
name: range_dt_occlusion
description: >
  A parked car at 20, 40 or 60 m hidden by a stopping van for 0, 2 or 4 s more: coasting drift
  and re-identification of RobMOT with the constant vs the range-dependent D_t (both fitted on
  KITTI train-minus-val), and the oracle.
scenarios: [occlusion_range]
trackers: [robmot, oracle]
seeds: {count: 8, start: 0}
grid:
  source.actors.1.stops.0.wait: [0, 2, 4]
list:
  - {source.actors.0.start: [20.0, 0.0], source.actors.1.start: [17.8, -56.0], tracker.set.dt_model: constant,
     tracker.set.dt_var_x: 0.023342, tracker.set.dt_var_y: 0.009464}
  - {source.actors.0.start: [20.0, 0.0], source.actors.1.start: [17.8, -56.0], tracker.set.dt_model: range,
     tracker.set.dt_var_x: 0.009722, tracker.set.dt_var_x_r2: 1.2241e-05,
     tracker.set.dt_var_y: 0.002771, tracker.set.dt_var_y_r2: 5.539e-06}
  - {source.actors.0.start: [40.0, 0.0], source.actors.1.start: [37.8, -56.0], tracker.set.dt_model: constant,
     tracker.set.dt_var_x: 0.023342, tracker.set.dt_var_y: 0.009464}
  - {source.actors.0.start: [40.0, 0.0], source.actors.1.start: [37.8, -56.0], tracker.set.dt_model: range,
     tracker.set.dt_var_x: 0.009722, tracker.set.dt_var_x_r2: 1.2241e-05,
     tracker.set.dt_var_y: 0.002771, tracker.set.dt_var_y_r2: 5.539e-06}
  - {source.actors.0.start: [60.0, 0.0], source.actors.1.start: [57.8, -56.0], tracker.set.dt_model: constant,
     tracker.set.dt_var_x: 0.023342, tracker.set.dt_var_y: 0.009464}
  - {source.actors.0.start: [60.0, 0.0], source.actors.1.start: [57.8, -56.0], tracker.set.dt_model: range,
     tracker.set.dt_var_x: 0.009722, tracker.set.dt_var_x_r2: 1.2241e-05,
     tracker.set.dt_var_y: 0.002771, tracker.set.dt_var_y_r2: 5.539e-06}
