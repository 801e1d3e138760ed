# Tuned by robmot tune: HOTA 73.99 on train-minus-val (10 sequences of data/kitti/detections/pointrcnn) (start 68.36)
# To redo: robmot tune --detections data/kitti/detections/pointrcnn --calib data/kitti/calib --preset pointrcnn --set output=online --workers 2 --out out/online_tuning/pointrcnn-online.yaml
preset: pointrcnn
set: {output: online, alpha_legit: 4.329, alpha_nconf: 1.617, alpha_conf: 0.6113, sigma: 4.636, sigma_est_certainty: 34.5,
  score_floor: 0.0475}
tuned:
  objective: HOTA
  value: 73.98571
  start_value: 68.361122
  units: {rates: percent}
  best_trial: 139
  trials: 200
  budget: 200
  seed: 0
  data:
    kind: kitti
    split: train-minus-val
    sequences: ['0000', '0002', '0003', '0004', '0005', '0007', 0009, '0011', '0017', '0020']
    detections: data/kitti/detections/pointrcnn
    labels: data/kitti/label_02
    calib: data/kitti/calib
    digest: e60db0d306cc1b1e
  fixed: {output: online}
  space:
    alpha_legit: {low: 0.285633, high: 142.8166, log: true}
    alpha_nconf: {low: -2.167712, high: 14.609704}
    alpha_conf: {low: -2.167712, high: 14.609704}
    sigma: {low: 0.5, high: 6}
    sigma_est_certainty: {low: 0.5, high: 50, log: true}
    score_floor: {low: 0.001, high: 14.28166, log: true}
  metrics: {HOTA: 73.98571, DetA: 69.71757, AssA: 78.657531, MOTA: 78.541839, IDF1: 88.067002, IDSW: 23,
    FP: 906, FN: 2438, TP: 13253, latency: 3.221311, never_reported: 13, fp: 906}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --detections data/kitti/detections/pointrcnn --calib data/kitti/calib --preset
    pointrcnn --set output=online --workers 2 --out out/online_tuning/pointrcnn-online.yaml
