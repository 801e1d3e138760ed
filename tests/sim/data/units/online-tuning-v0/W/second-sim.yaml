# Tuned by robmot tune: HOTA 56.40 on dense_traffic, parked_drift × 3 seeds, profile second (simulated) (start 56.40)
# To redo: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile second --preset second --set output=online --budget 1 --workers 2 --out out/W/second-sim.yaml
preset: second
set: {output: online, alpha_legit: 10.0, alpha_nconf: -1.0, alpha_conf: -2.0, sigma: 3.0, sigma_est_certainty: 4.0,
  score_floor: 0.01}
tuned:
  objective: HOTA
  value: 0.564033
  start_value: 0.564033
  best_trial: 0
  trials: 1
  budget: 1
  seed: 0
  data:
    kind: simulated
    profile: second
    scenarios: [dense_traffic, parked_drift]
    seeds: [0, 1, 2]
    runs: 6
    digest: c80422b11e2e5aa8
  fixed: {output: online}
  space:
    alpha_legit: {low: 0.054565, high: 27.282643, log: true}
    alpha_nconf: {low: -2.192498, high: 2.820284}
    alpha_conf: {low: -2.192498, high: 2.820284}
    sigma: {low: 0.5, high: 6}
    sigma_est_certainty: {low: 0.5, high: 50, log: true}
    score_floor: {low: 0.001, high: 2.728264, log: true}
  metrics: {HOTA: 0.564033, DetA: 0.406887, AssA: 0.786678, MOTA: 0.413671, IDF1: 0.572287, confirm_latency_frames: 31.762022,
    IDSW: 5, FP: 7, FN: 14055, ghost_tracks_confirmed: 0, ghost_frames_reported: 7, latency: 31.762022,
    fp: 7, runs: 6}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile second --preset second
    --set output=online --budget 1 --workers 2 --out out/W/second-sim.yaml
