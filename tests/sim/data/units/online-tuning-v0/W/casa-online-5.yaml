# Tuned by robmot tune: HOTA 70.10 on train-minus-val (10 sequences of data/kitti/detections/casa) (start 70.10)
# To redo: robmot tune --detections data/kitti/detections/casa --calib data/kitti/calib --preset casa --set output=online --workers 2 --budget 5 --out out/W/casa-online-5.yaml
preset: casa
set: {output: online, alpha_legit: 25.0, alpha_nconf: 0.0, alpha_conf: 0.0, sigma: 3.0, sigma_est_certainty: 4.0,
  score_floor: 0.01}
tuned:
  objective: HOTA
  value: 0.701034
  start_value: 0.701034
  best_trial: 0
  trials: 5
  budget: 5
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
  metrics: {HOTA: 0.701034, DetA: 0.647571, AssA: 0.760259, MOTA: 0.705245, IDF1: 0.828422, IDSW: 3, FP: 194,
    FN: 4428, TP: 11263, latency: 9.064516, never_reported: 38, fp: 194}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --detections data/kitti/detections/casa --calib data/kitti/calib --preset casa
    --set output=online --workers 2 --budget 5 --out out/W/casa-online-5.yaml
