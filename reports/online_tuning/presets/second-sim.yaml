# Tuned by robmot tune: HOTA 68.88 on dense_traffic, parked_drift × 3 seeds, profile second (simulated) (start 38.78)
# To redo: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile second --preset second --set output=online --budget 60 --workers 2 --out out/online_tuning/second-sim.yaml
preset: second
set: {output: online, alpha_legit: 0.2083, alpha_nconf: 0.5749, alpha_conf: -2.039, sigma: 3.577, sigma_est_certainty: 26.71,
  score_floor: 0.04321}
tuned:
  objective: HOTA
  value: 0.688787
  start_value: 0.3878
  best_trial: 38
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
    alpha_legit: {low: 0.056375, high: 28.187744, log: true}
    alpha_nconf: {low: -2.18499, high: 2.910078}
    alpha_conf: {low: -2.18499, high: 2.910078}
    sigma: {low: 0.5, high: 6}
    sigma_est_certainty: {low: 0.5, high: 50, log: true}
    score_floor: {low: 0.001, high: 2.818774, log: true}
  metrics: {HOTA: 0.688787, DetA: 0.680125, AssA: 0.697744, MOTA: 0.681969, IDF1: 0.770525, confirm_latency_frames: 12.511791,
    IDSW: 146, FP: 177, FN: 6198, ghost_tracks_confirmed: 0, ghost_frames_reported: 40, latency: 12.511791,
    fp: 40, runs: 6}
  date: '2026-12-15'
  robmot_version: 0.1.0
  command: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile second --preset second
    --set output=online --budget 60 --workers 2 --out out/online_tuning/second-sim.yaml
