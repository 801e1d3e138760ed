# Tuned by robmot tune: HOTA 70.59 on dense_traffic, parked_drift × 3 seeds, profile pointrcnn (simulated) (start 70.59)
# To redo: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile pointrcnn --preset pointrcnn --set output=online --budget 1 --workers 2 --out out/W/pointrcnn-sim.yaml
preset: pointrcnn
set: {output: online, alpha_legit: 35.0, alpha_nconf: 0.0, alpha_conf: 0.0, sigma: 4.0, sigma_est_certainty: 4.0,
  score_floor: 0.01}
tuned:
  objective: HOTA
  value: 0.705946
  start_value: 0.705946
  best_trial: 0
  trials: 1
  budget: 1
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
  metrics: {HOTA: 0.705946, DetA: 0.644263, AssA: 0.775371, MOTA: 0.652609, IDF1: 0.777317, confirm_latency_frames: 21.343646,
    IDSW: 13, FP: 138, FN: 8403, ghost_tracks_confirmed: 16, ghost_frames_reported: 135, latency: 21.343646,
    fp: 135, runs: 6}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile pointrcnn --preset pointrcnn
    --set output=online --budget 1 --workers 2 --out out/W/pointrcnn-sim.yaml
