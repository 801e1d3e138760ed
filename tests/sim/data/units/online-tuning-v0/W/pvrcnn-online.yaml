# Tuned by robmot tune: HOTA 70.75 on train-minus-val (10 sequences of data/kitti/detections/pvrcnn) (start 70.75)
# To redo: robmot tune --detections data/kitti/detections/pvrcnn --calib data/kitti/calib --preset pvrcnn --set output=online --budget 2 --workers 2 --out out/W/pvrcnn-online.yaml
preset: pvrcnn
set: {output: online, alpha_legit: 20.0, alpha_nconf: 0.5, alpha_conf: 0.5, sigma: 2.0, sigma_est_certainty: 4.0,
  score_floor: 0.01}
tuned:
  objective: HOTA
  value: 0.707541
  start_value: 0.707541
  best_trial: 0
  trials: 2
  budget: 2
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
  metrics: {HOTA: 0.707541, DetA: 0.653849, AssA: 0.767202, MOTA: 0.720349, IDF1: 0.835385, IDSW: 7, FP: 347,
    FN: 4034, TP: 11657, latency: 7.727554, never_reported: 56, fp: 347}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --detections data/kitti/detections/pvrcnn --calib data/kitti/calib --preset pvrcnn
    --set output=online --budget 2 --workers 2 --out out/W/pvrcnn-online.yaml
