# Tuned by robmot tune: HOTA 75.19 on train-minus-val (10 sequences of data/kitti/detections/second) (start 52.88)
# To redo: robmot tune --detections data/kitti/detections/second --calib data/kitti/calib --preset second --set output=online --workers 2 --out out/online_tuning/second-online.yaml
preset: second
set: {output: online, alpha_legit: 0.06576, alpha_nconf: 0.0757, alpha_conf: -0.788, sigma: 3.073, sigma_est_certainty: 15.15,
  score_floor: 0.01668}
tuned:
  objective: HOTA
  value: 75.194976
  start_value: 52.87994
  units: {rates: percent}
  best_trial: 176
  trials: 200
  budget: 200
  seed: 0
  data:
    kind: kitti
    split: train-minus-val
    sequences: ['0000', '0002', '0003', '0004', '0005', '0007', 0009, '0011', '0017', '0020']
    detections: data/kitti/detections/second
    labels: data/kitti/label_02
    calib: data/kitti/calib
    digest: 65ad2925cf755a76
  fixed: {output: online}
  space:
    alpha_legit: {low: 0.055193, high: 27.5966, log: true}
    alpha_nconf: {low: -2.1917, high: 2.846858}
    alpha_conf: {low: -2.1917, high: 2.846858}
    sigma: {low: 0.5, high: 6}
    sigma_est_certainty: {low: 0.5, high: 50, log: true}
    score_floor: {low: 0.001, high: 2.75966, log: true}
  metrics: {HOTA: 75.194976, DetA: 71.683923, AssA: 79.062416, MOTA: 80.568479, IDF1: 89.351015, IDSW: 35,
    FP: 747, FN: 2267, TP: 13424, latency: 3.419619, never_reported: 12, fp: 747}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --detections data/kitti/detections/second --calib data/kitti/calib --preset second
    --set output=online --workers 2 --out out/online_tuning/second-online.yaml
