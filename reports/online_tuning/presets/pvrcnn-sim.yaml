# Tuned by robmot tune: HOTA 74.61 on dense_traffic, parked_drift × 3 seeds, profile pvrcnn (simulated) (start 70.27)
# To redo: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile pvrcnn --preset pvrcnn --set output=online --budget 60 --workers 2 --out out/online_tuning/pvrcnn-sim.yaml
preset: pvrcnn
set: {output: online, alpha_legit: 1.551, alpha_nconf: 2.311, alpha_conf: -1.752, sigma: 2.639, sigma_est_certainty: 27.71,
  score_floor: 0.3064}
tuned:
  objective: HOTA
  value: 74.612826
  start_value: 70.265108
  units: {rates: percent}
  best_trial: 23
  trials: 60
  budget: 60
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
  metrics: {HOTA: 74.612826, DetA: 68.413115, AssA: 81.43628, MOTA: 68.549311, IDF1: 80.193005, confirm_latency_frames: 7.153351,
    IDSW: 74, FP: 1041, FN: 6599, ghost_tracks_confirmed: 197, ghost_frames_reported: 1026, latency: 7.153351,
    fp: 1026, runs: 6}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile pvrcnn --preset pvrcnn
    --set output=online --budget 60 --workers 2 --out out/online_tuning/pvrcnn-sim.yaml
