# Tuned by robmot tune: HOTA 74.19 on dense_traffic, parked_drift × 3 seeds, profile pointrcnn (simulated) (start 70.59)
# To redo: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile pointrcnn --preset pointrcnn --set output=online --budget 60 --workers 2 --out out/online_tuning/pointrcnn-sim.yaml
preset: pointrcnn
set: {output: online, alpha_legit: 7.28, alpha_nconf: 2.119, alpha_conf: -0.5149, sigma: 2.079, sigma_est_certainty: 21.45,
  score_floor: 0.01292}
tuned:
  objective: HOTA
  value: 74.19141
  start_value: 70.594577
  units: {rates: percent}
  best_trial: 46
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
    alpha_legit: {low: 0.286195, high: 143.09765, log: true}
    alpha_nconf: {low: -2.174365, high: 14.65952}
    alpha_conf: {low: -2.174365, high: 14.65952}
    sigma: {low: 0.5, high: 6}
    sigma_est_certainty: {low: 0.5, high: 50, log: true}
    score_floor: {low: 0.001, high: 14.309765, log: true}
  metrics: {HOTA: 74.19141, DetA: 67.933305, AssA: 81.101599, MOTA: 68.324193, IDF1: 80.631161, confirm_latency_frames: 7.982823,
    IDSW: 56, FP: 520, FN: 7196, ghost_tracks_confirmed: 87, ghost_frames_reported: 516, latency: 7.982823,
    fp: 516, runs: 6}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile pointrcnn --preset pointrcnn
    --set output=online --budget 60 --workers 2 --out out/online_tuning/pointrcnn-sim.yaml
