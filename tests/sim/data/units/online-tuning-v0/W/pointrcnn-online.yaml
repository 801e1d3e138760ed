# Tuned by robmot tune: HOTA 68.36 on train-minus-val (10 sequences of data/kitti/detections/pointrcnn) (start 68.36)
# To redo: robmot tune --detections data/kitti/detections/pointrcnn --calib data/kitti/calib --preset pointrcnn --set output=online --budget 2 --workers 2 --out out/W/pointrcnn-online.yaml
preset: pointrcnn
set: {output: online, alpha_legit: 35.0, alpha_nconf: 0.0, alpha_conf: 0.0, sigma: 4.0, sigma_est_certainty: 4.0,
  score_floor: 0.01}
tuned:
  objective: HOTA
  value: 0.683611
  start_value: 0.683611
  best_trial: 0
  trials: 2
  budget: 2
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
  metrics: {HOTA: 0.683611, DetA: 0.634768, AssA: 0.737269, MOTA: 0.711618, IDF1: 0.83203, IDSW: 3, FP: 257,
    FN: 4265, TP: 11426, latency: 8.928161, never_reported: 31, fp: 257}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --detections data/kitti/detections/pointrcnn --calib data/kitti/calib --preset
    pointrcnn --set output=online --budget 2 --workers 2 --out out/W/pointrcnn-online.yaml
