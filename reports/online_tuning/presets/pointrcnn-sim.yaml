# Tuned by robmot tune: HOTA 68.63 on dense_traffic, parked_drift × 3 seeds, profile pointrcnn (simulated) (start 62.65)
# To redo: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile pointrcnn --preset pointrcnn --set output=online --budget 60 --workers 2 --out out/online_tuning/pointrcnn-sim.yaml
preset: pointrcnn
set: {output: online, alpha_legit: 0.6021, alpha_nconf: 4.595, alpha_conf: -1.74, sigma: 2.88, sigma_est_certainty: 45.39,
  score_floor: 0.005761}
tuned:
  objective: HOTA
  value: 0.686346
  start_value: 0.626512
  best_trial: 47
  trials: 60
  budget: 60
  seed: 0
  data:
    kind: simulated
    profile: pointrcnn
    scenarios: [dense_traffic, parked_drift]
    seeds: [0, 1, 2]
    runs: 6
    digest: e5a2d0622c1063c6
  fixed: {output: online}
  space:
    alpha_legit: {low: 0.290428, high: 145.213967, log: true}
    alpha_nconf: {low: -2.154219, high: 15.337107}
    alpha_conf: {low: -2.154219, high: 15.337107}
    sigma: {low: 0.5, high: 6}
    sigma_est_certainty: {low: 0.5, high: 50, log: true}
    score_floor: {low: 0.001, high: 14.521397, log: true}
  metrics: {HOTA: 0.686346, DetA: 0.678702, AssA: 0.694581, MOTA: 0.665535, IDF1: 0.762661, confirm_latency_frames: 11.015343,
    IDSW: 207, FP: 680, FN: 5971, ghost_tracks_confirmed: 73, ghost_frames_reported: 418, latency: 11.015343,
    fp: 418, runs: 6}
  date: '2026-12-15'
  robmot_version: 0.1.0
  command: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile pointrcnn --preset pointrcnn
    --set output=online --budget 60 --workers 2 --out out/online_tuning/pointrcnn-sim.yaml
