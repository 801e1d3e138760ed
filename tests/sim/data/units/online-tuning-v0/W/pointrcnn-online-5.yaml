# Tuned by robmot tune: HOTA 72.52 on train-minus-val (10 sequences of data/kitti/detections/pointrcnn) (start 68.36)
# To redo: robmot tune --detections data/kitti/detections/pointrcnn --calib data/kitti/calib --preset pointrcnn --set output=online --workers 2 --budget 5 --out out/W/pointrcnn-online-5.yaml
preset: pointrcnn
set: {output: online, alpha_legit: 9.466, alpha_nconf: -0.0878, alpha_conf: -0.8933, sigma: 5.907, sigma_est_certainty: 27.09,
  score_floor: 1.12}
tuned:
  objective: HOTA
  value: 0.725214
  start_value: 0.683611
  best_trial: 2
  trials: 5
  budget: 5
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
  metrics: {HOTA: 0.725214, DetA: 0.680361, AssA: 0.774439, MOTA: 0.761328, IDF1: 0.864269, IDSW: 29,
    FP: 1042, FN: 2674, TP: 13017, latency: 4.312155, never_reported: 17, fp: 1042}
  date: '2026-12-24'
  robmot_version: 0.1.0
  command: robmot tune --detections data/kitti/detections/pointrcnn --calib data/kitti/calib --preset
    pointrcnn --set output=online --workers 2 --budget 5 --out out/W/pointrcnn-online-5.yaml
