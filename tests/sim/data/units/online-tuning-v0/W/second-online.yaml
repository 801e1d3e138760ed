# Tuned by robmot tune: HOTA 54.86 on train-minus-val (10 sequences of data/kitti/detections/second) (start 52.88)
# To redo: robmot tune --detections data/kitti/detections/second --calib data/kitti/calib --preset second --set output=online --budget 2 --workers 2 --out out/W/second-online.yaml
preset: second
set: {output: online, alpha_legit: 1.54, alpha_nconf: 1.943, alpha_conf: 0.67, sigma: 1.513, sigma_est_certainty: 2.964,
  score_floor: 0.2979}
tuned:
  objective: HOTA
  value: 0.548621
  start_value: 0.528799
  best_trial: 1
  trials: 2
  budget: 2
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
  metrics: {HOTA: 0.548621, DetA: 0.459204, AssA: 0.656411, MOTA: 0.482442, IDF1: 0.637948, IDSW: 302,
    FP: 11, FN: 7808, TP: 7883, latency: 15.25, never_reported: 99, fp: 11}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --detections data/kitti/detections/second --calib data/kitti/calib --preset second
    --set output=online --budget 2 --workers 2 --out out/W/second-online.yaml
