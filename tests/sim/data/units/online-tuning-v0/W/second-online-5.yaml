# Tuned by robmot tune: HOTA 66.21 on train-minus-val (10 sequences of data/kitti/detections/second) (start 52.88)
# To redo: robmot tune --detections data/kitti/detections/second --calib data/kitti/calib --preset second --set output=online --workers 2 --budget 5 --out out/W/second-online-5.yaml
preset: second
set: {output: online, alpha_legit: 1.829, alpha_nconf: -1.567, alpha_conf: -1.809, sigma: 5.907, sigma_est_certainty: 27.09,
  score_floor: 0.3353}
tuned:
  objective: HOTA
  value: 0.662091
  start_value: 0.528799
  best_trial: 2
  trials: 5
  budget: 5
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
  metrics: {HOTA: 0.662091, DetA: 0.60714, AssA: 0.723406, MOTA: 0.673316, IDF1: 0.786959, IDSW: 15, FP: 606,
    FN: 4505, TP: 11186, latency: 8.096573, never_reported: 58, fp: 606}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --detections data/kitti/detections/second --calib data/kitti/calib --preset second
    --set output=online --workers 2 --budget 5 --out out/W/second-online-5.yaml
