# The regression suite of `robmot regress` (sim/regress/): the scenarios that stress what the
# paper is about — prolonged occlusion, distant objects, ghosts, parked-car drift — plus dense
# traffic for identity switches, each run for 5 seeds on the scripted source (no simulator),
# at the scenario's full length where the stressed event needs it. 25 runs take ~10 s warm on
# one core; the committed baseline is scenarios/regress/baseline-robmot.json
# (`robmot regress --update` on the default tracker robmot).
name: robmot-regress
description: >
  Prolonged occlusion, distant objects, ghost storm, parked drift and dense traffic × 5 seeds;
  each metric is compared with the committed baseline seed by seed (paired differences).
seeds: [0, 1, 2, 3, 4]
cases:
  # two cars hidden 50+ frames (building, moving truck), seen again at ~6.5-12.5 s: full 20 s
  - {name: prolonged_occlusion, scenario: prolonged_occlusion, duration: 20.0}
  # vehicles 50-100 m ahead, sparse low-score detections; 20 s lets the closing car come in
  - {name: distant_objects, scenario: distant_objects, duration: 20.0}
  # ~1 ghost sequence/frame + clutter + duplicates (SECOND profile); the truck's lane change
  # is at 6-10 s
  - {name: ghost_storm, scenario: ghost_storm, duration: 20.0}
  # parked cars hidden by a bus/truck while the ego waits (2-16 s), then the side street at ~21 s
  - {name: parked_drift, scenario: parked_drift, duration: 30.0}
  # 60 vehicles in mutual occlusion: identity switches; 10 s is plenty of lane-speed shuffling
  - {name: dense_traffic, scenario: dense_traffic, duration: 10.0}

# The comparison is paired by seed (sim/regress/baseline.py): runs are deterministic and a
# seed fixes truth and sensor noise, so seed i now and seed i in the baseline saw the same
# detections. noise = max(floor_abs, rel * |value|) is the smallest change that counts, about
# one unit of the metric's resolution on these runs. A metric regresses when every seed lost
# more than the noise, when the mean loss exceeds the noise and its 95 % t-interval over the
# seeds excludes zero, or when the mean over seeds moved by more than
#   allowed = max(abs, rel * |value|), abs = max(floor_abs, k_se * std_over_seeds / sqrt(n)),
# k_se = 2 standard errors of the 5-seed mean (written into the baseline by --update; the only
# rule when a baseline has no per_seed). The same tracker reproduces the baseline exactly.
tolerance: {k_se: 2.0}
# rates (HOTA ... IDF1, drift_coverage, reid_rate) in percent, so their floors are percentage
# points; a suite file without `units` was written when rates were fractions (0.01 = 1 point)
units: {rates: percent}
metrics:
  # floor_abs in the metric's unit (rates: points; counts: per run); rel = fraction of |value|
  HOTA: {floor_abs: 1.0}
  DetA: {floor_abs: 1.0}
  AssA: {floor_abs: 1.0}
  MOTA: {floor_abs: 1.0}
  IDF1: {floor_abs: 1.0}
  IDSW: {floor_abs: 1.0, rel: 0.05}
  FP: {floor_abs: 1.0, rel: 0.02}
  FN: {floor_abs: 2.0, rel: 0.01}
  drift_mean_m: {floor_abs: 0.05, rel: 0.05}            # [m]
  drift_coverage: {floor_abs: 2.0}                      # % of hidden frames with drift
  reid_rate: {floor_abs: 2.0}                           # [%]
  ghost_tracks_confirmed: {floor_abs: 0.4, rel: 0.05}   # 0.4 = 2 more ghosts over 5 seeds
  ghost_frames_reported: {floor_abs: 1.0, rel: 0.05}
  confirm_latency_frames: {floor_abs: 0.5, rel: 0.05}   # [frames]
