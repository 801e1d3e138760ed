# Tuned by robmot tune: HOTA 75.99 on train-minus-val (10 sequences of data/kitti/detections/pvrcnn) (start 70.75)
# To redo: robmot tune --detections data/kitti/detections/pvrcnn --calib data/kitti/calib --preset pvrcnn --set output=online --workers 2 --out out/online_tuning/pvrcnn-online.yaml
preset: pvrcnn
set: {output: online, alpha_legit: 1.007, alpha_nconf: 1.416, alpha_conf: 0.9823, sigma: 5.229, sigma_est_certainty: 24.23,
  score_floor: 6.038}
tuned:
  objective: HOTA
  value: 75.992395
  start_value: 70.754116
  units: {rates: percent}
  best_trial: 26
  trials: 200
  budget: 200
  seed: 0
  data:
    kind: kitti
    split: train-minus-val
    sequences: ['0000', '0002', '0003', '0004', '0005', '0007', 0009, '0011', '0017', '0020']
    detections: data/kitti/detections/pvrcnn
    labels: data/kitti/label_02
    calib: data/kitti/calib
    digest: 09b79ff50a47503c
  fixed: {output: online}
  space:
    alpha_legit: {low: 0.158974, high: 79.48678, log: true}
    alpha_nconf: {low: -2.178, high: 8.118777}
    alpha_conf: {low: -2.178, high: 8.118777}
    sigma: {low: 0.5, high: 6}
    sigma_est_certainty: {low: 0.5, high: 50, log: true}
    score_floor: {low: 0.001, high: 7.948678, log: true}
  metrics: {HOTA: 75.992395, DetA: 72.015512, AssA: 80.384205, MOTA: 79.663501, IDF1: 88.99852, IDSW: 42,
    FP: 1086, FN: 2063, TP: 13628, latency: 2.27248, never_reported: 12, fp: 1086}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --detections data/kitti/detections/pvrcnn --calib data/kitti/calib --preset pvrcnn
    --set output=online --workers 2 --out out/online_tuning/pvrcnn-online.yaml
