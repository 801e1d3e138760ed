# Tuned by robmot tune: HOTA 70.92 on dense_traffic, parked_drift × 3 seeds, profile casa (simulated) (start 70.92)
# To redo: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile casa --preset casa --set output=online --budget 1 --workers 2 --out out/W/casa-sim.yaml
preset: casa
set: {output: online, alpha_legit: 25.0, alpha_nconf: 0.0, alpha_conf: 0.0, sigma: 3.0, sigma_est_certainty: 4.0,
  score_floor: 0.01}
tuned:
  objective: HOTA
  value: 0.709187
  start_value: 0.709187
  best_trial: 0
  trials: 1
  budget: 1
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
  metrics: {HOTA: 0.709187, DetA: 0.657141, AssA: 0.766687, MOTA: 0.66572, IDF1: 0.787695, confirm_latency_frames: 22.783402,
    IDSW: 11, FP: 14, FN: 8270, ghost_tracks_confirmed: 3, ghost_frames_reported: 14, latency: 22.783402,
    fp: 14, runs: 6}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile casa --preset casa --set
    output=online --budget 1 --workers 2 --out out/W/casa-sim.yaml
