# Tuned by robmot tune: HOTA 67.80 on dense_traffic, parked_drift × 3 seeds, profile pvrcnn (simulated) (start 56.66)
# To redo: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile pvrcnn --preset pvrcnn --set output=online --budget 60 --workers 2 --out out/online_tuning/pvrcnn-sim.yaml
preset: pvrcnn
set: {output: online, alpha_legit: 0.6996, alpha_nconf: 2.448, alpha_conf: -1.674, sigma: 4.457, sigma_est_certainty: 25.13,
  score_floor: 0.001468}
tuned:
  objective: HOTA
  value: 0.678013
  start_value: 0.566573
  best_trial: 35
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
    alpha_legit: {low: 0.162496, high: 81.247834, log: true}
    alpha_nconf: {low: -2.157425, high: 8.563372}
    alpha_conf: {low: -2.157425, high: 8.563372}
    sigma: {low: 0.5, high: 6}
    sigma_est_certainty: {low: 0.5, high: 50, log: true}
    score_floor: {low: 0.001, high: 8.124783, log: true}
  metrics: {HOTA: 0.678013, DetA: 0.678584, AssA: 0.677987, MOTA: 0.671653, IDF1: 0.752375, confirm_latency_frames: 10.566877,
    IDSW: 214, FP: 583, FN: 5937, ghost_tracks_confirmed: 44, ghost_frames_reported: 343, latency: 10.566877,
    fp: 343, runs: 6}
  date: '2026-12-15'
  robmot_version: 0.1.0
  command: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile pvrcnn --preset pvrcnn
    --set output=online --budget 60 --workers 2 --out out/online_tuning/pvrcnn-sim.yaml
