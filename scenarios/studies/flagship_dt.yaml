# Flagship 1 — D_t ablation over the five detector profiles, in the shape of the paper's Table
# "ref_analysis" (HOTA, MOTA, IDSW, MT with and without D_t). Each profile runs with its own
# preset (noise.profile coupled with tracker.preset); robmot has D_t in S, robmot-no-dt not.
# Scenarios: the mix where localisation noise matters — parked cars seen through jitter and
# hidden (parked_drift), prolonged occlusions (prolonged_occlusion), many close vehicles
# (dense_traffic) and sparse distant detections (distant_objects).
#   robmot study scenarios/studies/flagship_dt.yaml --out runs/flagship_dt \
#     && robmot report runs/flagship_dt --publish reports/dt_ablation
name: flagship_dt
description: >
  D_t ablation (paper Table "ref_analysis"): RobMOT with and without the detector-noise term
  D_t in the innovation covariance, over the five detector profiles, on a mix of four
  scripted scenarios, 6 seeds.
scenarios: [parked_drift, prolonged_occlusion, dense_traffic, distant_objects]
trackers: [robmot, robmot-no-dt]
seeds: {count: 6, start: 0}
grid:
  noise.profile: [virconv, casa, pointrcnn, pvrcnn, second]
couple: {noise.profile: tracker.preset}
