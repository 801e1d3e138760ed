# Tuned by robmot tune: HOTA 70.27 on dense_traffic, parked_drift × 3 seeds, profile pvrcnn (simulated) (start 70.27)
# To redo: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile pvrcnn --preset pvrcnn --set output=online --budget 1 --workers 2 --out out/W/pvrcnn-sim.yaml
preset: pvrcnn
set: {output: online, alpha_legit: 20.0, alpha_nconf: 0.5, alpha_conf: 0.5, sigma: 2.0, sigma_est_certainty: 4.0,
  score_floor: 0.01}
tuned:
  objective: HOTA
  value: 0.702651
  start_value: 0.702651
  best_trial: 0
  trials: 1
  budget: 1
  seed: 0
  data:
    kind: simulated
    profile: pvrcnn
    scenarios: [dense_traffic, parked_drift]
    seeds: [0, 1, 2]
    runs: 6
    digest: cba4e0e160b0e116
  fixed: {output: online}
  space:
    alpha_legit: {low: 0.159087, high: 79.543421, log: true}
    alpha_nconf: {low: -2.183437, high: 8.12478}
    alpha_conf: {low: -2.183437, high: 8.12478}
    sigma: {low: 0.5, high: 6}
    sigma_est_certainty: {low: 0.5, high: 50, log: true}
    score_floor: {low: 0.001, high: 7.954342, log: true}
  metrics: {HOTA: 0.702651, DetA: 0.639566, AssA: 0.773404, MOTA: 0.647976, IDF1: 0.778929, confirm_latency_frames: 18.648102,
    IDSW: 22, FP: 91, FN: 8602, ghost_tracks_confirmed: 17, ghost_frames_reported: 91, latency: 18.648102,
    fp: 91, runs: 6}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile pvrcnn --preset pvrcnn
    --set output=online --budget 1 --workers 2 --out out/W/pvrcnn-sim.yaml
