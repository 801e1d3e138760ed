# Tuned by robmot tune: HOTA 73.06 on dense_traffic, parked_drift × 3 seeds, profile second (simulated) (start 56.40)
# To redo: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile second --preset second --set output=online --budget 60 --workers 2 --out out/online_tuning/second-sim.yaml
preset: second
set: {output: online, alpha_legit: 0.38, alpha_nconf: 0.6338, alpha_conf: -1.621, sigma: 2.867, sigma_est_certainty: 3.271,
  score_floor: 0.009376}
tuned:
  objective: HOTA
  value: 73.063875
  start_value: 56.403309
  units: {rates: percent}
  best_trial: 50
  trials: 60
  budget: 60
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
  metrics: {HOTA: 73.063875, DetA: 67.397572, AssA: 79.381965, MOTA: 68.334171, IDF1: 78.873534, confirm_latency_frames: 10.810494,
    IDSW: 67, FP: 373, FN: 7386, ghost_tracks_confirmed: 92, ghost_frames_reported: 367, latency: 10.810494,
    fp: 367, runs: 6}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile second --preset second
    --set output=online --budget 60 --workers 2 --out out/online_tuning/second-sim.yaml
