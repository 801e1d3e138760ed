# Tuned by robmot tune: HOTA 74.10 on train-minus-val (10 sequences of data/kitti/detections/pvrcnn) (start 70.75)
# To redo: robmot tune --detections data/kitti/detections/pvrcnn --calib data/kitti/calib --preset pvrcnn --set output=online --workers 2 --budget 5 --out out/W/pvrcnn-online-5.yaml
preset: pvrcnn
set: {output: online, alpha_legit: 5.269, alpha_nconf: -0.9016, alpha_conf: -1.396, sigma: 5.907, sigma_est_certainty: 27.09,
  score_floor: 0.7288}
tuned:
  objective: HOTA
  value: 0.740956
  start_value: 0.707541
  best_trial: 2
  trials: 5
  budget: 5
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
  metrics: {HOTA: 0.740956, DetA: 0.706784, AssA: 0.778921, MOTA: 0.782041, IDF1: 0.86973, IDSW: 30, FP: 1303,
    FN: 2087, TP: 13604, latency: 3.585366, never_reported: 10, fp: 1303}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --detections data/kitti/detections/pvrcnn --calib data/kitti/calib --preset pvrcnn
    --set output=online --workers 2 --budget 5 --out out/W/pvrcnn-online-5.yaml
