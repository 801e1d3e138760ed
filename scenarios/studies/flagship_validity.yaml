# Flagship 2 — trajectory validity ablation over the five detector profiles, in the shape of
# the paper's Table "w_wo_track_val" (HOTA, MOTA, IDSW with and without the mechanism).
# robmot-no-validity replaces the validity score by the usual baseline: a score threshold at
# the preset's α_nconf and a fixed max-age. Scenarios: heavy ghost sequences and clutter
# (ghost_storm), low-scoring distant vehicles (distant_objects), many close vehicles
# (dense_traffic) and parked cars with occlusions (parked_drift).
#   robmot study scenarios/studies/flagship_validity.yaml --out runs/flagship_validity \
#     && robmot report runs/flagship_validity --publish reports/validity_ablation
name: flagship_validity
description: >
  Trajectory validity ablation (paper Table "w_wo_track_val"): RobMOT with its validity score
  against a score-threshold + max-age baseline, over the five detector profiles, on a mix of
  four scripted scenarios, 6 seeds.
scenarios: [ghost_storm, distant_objects, dense_traffic, parked_drift]
trackers: [robmot, robmot-no-validity]
seeds: {count: 6, start: 0}
grid:
  noise.profile: [virconv, casa, pointrcnn, pvrcnn, second]
couple: {noise.profile: tracker.preset}
