# Tuned by robmot tune: HOTA 75.86 on dense_traffic, parked_drift × 3 seeds, profile casa (simulated) (start 70.92)
# To redo: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile casa --preset casa --set output=online --budget 60 --workers 2 --out out/online_tuning/casa-sim.yaml
preset: casa
set: {output: online, alpha_legit: 3.894, alpha_nconf: 1.369, alpha_conf: -2.155, sigma: 3.088, sigma_est_certainty: 10.56,
  score_floor: 0.04586}
tuned:
  objective: HOTA
  value: 75.863757
  start_value: 70.918685
  units: {rates: percent}
  best_trial: 6
  trials: 60
  budget: 60
  seed: 0
  data:
    kind: simulated
    profile: casa
    scenarios: [dense_traffic, parked_drift]
    seeds: [0, 1, 2]
    runs: 6
    digest: 5550bfbdefd18ea6
  fixed: {output: online}
  space:
    alpha_legit: {low: 0.145673, high: 72.836728, log: true}
    alpha_nconf: {low: -7.358648, high: 7.642629}
    alpha_conf: {low: -7.358648, high: 7.642629}
    sigma: {low: 0.5, high: 6}
    sigma_est_certainty: {low: 0.5, high: 50, log: true}
    score_floor: {low: 0.001, high: 7.283673, log: true}
  metrics: {HOTA: 75.863757, DetA: 72.679195, AssA: 79.301639, MOTA: 73.658245, IDF1: 81.60857, confirm_latency_frames: 12.322925,
    IDSW: 54, FP: 318, FN: 6135, ghost_tracks_confirmed: 104, ghost_frames_reported: 307, latency: 12.322925,
    fp: 307, runs: 6}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile casa --preset casa --set
    output=online --budget 60 --workers 2 --out out/online_tuning/casa-sim.yaml
