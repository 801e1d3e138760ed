# Tuned by robmot tune: HOTA 67.18 on dense_traffic, parked_drift × 3 seeds, profile casa (simulated) (start 48.54)
# To redo: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile casa --preset casa --set output=online --budget 60 --workers 2 --out out/online_tuning/casa-sim.yaml
preset: casa
set: {output: online, alpha_legit: 0.1881, alpha_nconf: 0.3403, alpha_conf: -4.06, sigma: 3.189, sigma_est_certainty: 4.071,
  score_floor: 0.432}
tuned:
  objective: HOTA
  value: 0.671756
  start_value: 0.485444
  best_trial: 42
  trials: 60
  budget: 60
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
    alpha_legit: {low: 0.156896, high: 78.44811, log: true}
    alpha_nconf: {low: -7.153303, high: 8.125003}
    alpha_conf: {low: -7.153303, high: 8.125003}
    sigma: {low: 0.5, high: 6}
    sigma_est_certainty: {low: 0.5, high: 50, log: true}
    score_floor: {low: 0.001, high: 7.844811, log: true}
  metrics: {HOTA: 0.671756, DetA: 0.65335, AssA: 0.690832, MOTA: 0.635921, IDF1: 0.750009, confirm_latency_frames: 9.917724,
    IDSW: 239, FP: 1005, FN: 6220, ghost_tracks_confirmed: 306, ghost_frames_reported: 726, latency: 9.917724,
    fp: 726, runs: 6}
  date: '2026-12-15'
  robmot_version: 0.1.0
  command: robmot tune --scenarios parked_drift,dense_traffic --seeds 3 --profile casa --preset casa --set
    output=online --budget 60 --workers 2 --out out/online_tuning/casa-sim.yaml
