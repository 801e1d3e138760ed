# Tuned by robmot tune: HOTA 79.14 on train-minus-val (10 sequences of data/kitti/detections/casa) (start 70.10)
# To redo: robmot tune --detections data/kitti/detections/casa --calib data/kitti/calib --preset casa --set output=online --workers 2 --out out/online_tuning/casa-online.yaml
preset: casa
set: {output: online, alpha_legit: 0.8314, alpha_nconf: 0.9444, alpha_conf: 0.05601, sigma: 3.671, sigma_est_certainty: 17.05,
  score_floor: 0.3342}
tuned:
  objective: HOTA
  value: 79.142391
  start_value: 70.103386
  units: {rates: percent}
  best_trial: 199
  trials: 200
  budget: 200
  seed: 0
  data:
    kind: kitti
    split: train-minus-val
    sequences: ['0000', '0002', '0003', '0004', '0005', '0007', 0009, '0011', '0017', '0020']
    detections: data/kitti/detections/casa
    labels: data/kitti/label_02
    calib: data/kitti/calib
    digest: bb8358142cd670f8
  fixed: {output: online}
  space:
    alpha_legit: {low: 0.149102, high: 74.55116, log: true}
    alpha_nconf: {low: -7.229016, high: 7.771187}
    alpha_conf: {low: -7.229016, high: 7.771187}
    sigma: {low: 0.5, high: 6}
    sigma_est_certainty: {low: 0.5, high: 50, log: true}
    score_floor: {low: 0.001, high: 7.455116, log: true}
  metrics: {HOTA: 79.142391, DetA: 75.960195, AssA: 82.652332, MOTA: 84.220254, IDF1: 91.433257, IDSW: 26,
    FP: 779, FN: 1671, TP: 14020, latency: 1.771505, never_reported: 7, fp: 779}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --detections data/kitti/detections/casa --calib data/kitti/calib --preset casa
    --set output=online --workers 2 --out out/online_tuning/casa-online.yaml
